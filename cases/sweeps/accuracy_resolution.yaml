# Speed/accuracy study (docs/accuracy-vs-cost.md), part 1: resolution, the paper's Fig. 8 with a
# cost axis. T3 on the S1 seawall at l0 = 0.02 ... 0.005 (dt scaled with l0); errors at g22 and
# p7 against the finest run:
#   python3 -m cpmflume sweep run cases/sweeps/accuracy_resolution.yaml --ranks 2
#   python3 -m cpmflume sweep accuracy cases/sweeps/accuracy_resolution.yaml --reference l0_0.005 \
#       --columns g22.eta,p7.pdyn --time-column t_lab
# Cost on this 2-core machine: l0 = 0.02 about 15 min, 0.01 about 1 h, 0.0075 about 2.5 h and
# 0.005 about 4-5 h on 2 ranks; a run longer than a working session needs its checkpoint kept
# (a stopped run continues from it).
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
