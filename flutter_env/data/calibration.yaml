# Written by scripts/calibrate.py -- do not edit by hand. Model v1 (the default).
# linear flutter V_f = 767.000 m/s, f_f = 55.1000 Hz; plate pitch inertia 0.00352 kg m^2 (+ hub 0.00698);
# elastic branch [45.46, 171.43] Hz; servo at V = 0: bandwidth 21.35 Hz, overshoot 9.1 %
# nonlinear checks S1S2S3S4S5S6 met; onset (e 0.2 deg) delta0 0.5/1/2 deg: 730/690/690 m/s
fin:
  root_chord: 0.28
  tip_chord: 0.14
  span: 0.315
  sweep: 0.07
  thickness: 0.004415238
  axis_x: 0.155007448
pid:
  kp: 1200.0
  ki: 1884.956
  kd: 1.0
