# Written by scripts/calibrate.py -- do not edit by hand. Model v1 (the default).
# linear flutter V_f = 767.000 m/s, f_f = 55.1000 Hz; plate pitch inertia 0.00629 kg m^2 (+ hub 0.00421);
# elastic branch [47.62, 187.1] Hz; servo at V = 0: bandwidth 21.35 Hz, overshoot 9.7 %
# nonlinear checks S1S2S3S4S5S6S7S8 met; onset (e 0.2 deg) delta0 0.5/1/2 deg: 635/625/620 m/s
fin:
  root_chord: 0.3
  tip_chord: 0.15
  span: 0.35625
  sweep: 0.075
  thickness: 0.005913722
  axis_x: 0.156953262
pid:
  kp: 1200.0
  ki: 1884.956
  kd: 1.0
