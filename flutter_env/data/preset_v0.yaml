# Model v0 (flutter_env 0.1, env ids *-v0): the first stand-in fin, calibrated to the paper's
# linear flutter point only (scripts/calibrate.py as of v0). Kept so that v0 numbers reproduce:
#   --set fin.preset=v0, or `fin: {preset: v0}` in a --config file, or the *-v0 env ids.
# linear flutter V_f = 767.000 m/s, f_f = 55.1000 Hz; plate pitch inertia 0.00623 kg m^2 (+ hub 0.00427);
# elastic branch [52.34, 147.56] Hz; servo at V = 0: bandwidth 21.35 Hz, overshoot 9.4 %
# Freeplay is stabilising on this fin (contact-regime V_f rises as the contact softens): the
# freeplay oscillation starts just above linear flutter for every delta0 and e (docs/model.md).
fin:
  root_chord: 0.36
  tip_chord: 0.18
  span: 0.27
  sweep: 0.09
  thickness: 0.003758167
  axis_x: 0.216960274
pid:
  kp: 1200.0
  ki: 1884.956
  kd: 1.0
