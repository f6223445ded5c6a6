# Speed/accuracy study (docs/accuracy-vs-cost.md), part 3: modelling only what the scene needs.
# The Goring paddle on the full flume (the reference) against the directly placed first-order
# solitary wave on the shortened flume (t3_direct.yaml starts at x = 4.44) and on the full one,
# T3 on S1 at l0 = 0.02; compare in the lab clock (t_lab = 0 when the crest passes g1):
#   python3 -m cpmflume sweep run cases/sweeps/accuracy_initialisation.yaml --parallel 2
#   python3 -m cpmflume sweep accuracy cases/sweeps/accuracy_initialisation.yaml --reference paddle \
#       --columns g22.eta,p7.pdyn,overtopping.volume --time-column t_lab
sweep:
  name: accuracy_initialisation
  case: ../t3.yaml
  set:
    resolution.l0: 0.02
    time.dt: 2.0e-3
    output.snapshot_interval: 0
    output.timeseries_interval: 0.01
    output.monitor_every: 0
  runs:
    - {name: paddle}
    - {name: direct_short, case: ../t3_direct.yaml}
    - {name: direct_full, case: ../t3_direct.yaml, flume.bed: "[[0, 0], [7.0, 0], [15.0, 0.4]]"}
