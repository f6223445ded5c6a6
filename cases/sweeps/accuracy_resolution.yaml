# Speed/accuracy study (docs/accuracy-vs-cost.md), part 1: resolution, the paper's Fig. 8 with a
# cost axis. T3 on the S1 seawall at l0 = 0.02 ... 0.005 (dt scaled with l0); errors at g22 and
# p7 against the finest run:
#   python3 -m cpmflume sweep run cases/sweeps/accuracy_resolution.yaml --ranks 2
#   python3 -m cpmflume sweep accuracy cases/sweeps/accuracy_resolution.yaml --reference l0_0.005 \
#       --columns g22.eta,p7.pdyn --time-column t_lab
# The runs end at t = 12 s (the T3 overtopping is over by 10.3 s). Cost on 1 rank on session 7's
# machine (2.5x faster than session 5-6's): l0 = 0.02 3.6 min, 0.01 30 min, 0.0075 about 75 min,
# 0.005 about 2.5 h (2 ranks: about half); a stopped run continues from its checkpoint.
sweep:
  name: accuracy_resolution
  case: ../t3.yaml
  set:
    time.end: 12.0
    output.snapshot_interval: 0
    output.timeseries_interval: 0.01
    output.monitor_every: 0
  runs:
    - {name: l0_0.02, resolution.l0: 0.02, time.dt: 2.0e-3}
    - {name: l0_0.01, resolution.l0: 0.01, time.dt: 1.0e-3}
    - {name: l0_0.0075, resolution.l0: 0.0075, time.dt: 7.5e-4}
    - {name: l0_0.005, resolution.l0: 0.005, time.dt: 5.0e-4}
