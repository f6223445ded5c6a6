# The speed/accuracy study (docs/accuracy-vs-cost.md): T3 on the S1 seawall, each choice a run.
# Errors at g22 (surface elevation) and p7 (dynamic pressure) against the finest run "l0_0.005":
#   python3 -m cpmflume sweep run cases/sweeps/accuracy_vs_cost.yaml --ranks 2
#   python3 -m cpmflume sweep accuracy cases/sweeps/accuracy_vs_cost.yaml --reference l0_0.005 \
#       --columns g22.eta,p7.pdyn --time-column t_lab
# The l0 = 0.005 reference takes several hours on 2 ranks; the others minutes to an hour.
sweep:
  name: accuracy_vs_cost
  case: ../t3.yaml
  set:
    output.snapshot_interval: 0
    output.timeseries_interval: 0.01
    output.monitor_every: 0
  runs:
    # resolution (the paper's Fig. 8, with the cost axis); dt scaled with l0
    - {name: l0_0.02, resolution.l0: 0.02, time.dt: 2.0e-3}
    - {name: l0_0.01, resolution.l0: 0.01, time.dt: 1.0e-3}
    - {name: l0_0.0075, resolution.l0: 0.0075, time.dt: 7.5e-4}
    - {name: l0_0.005, resolution.l0: 0.005, time.dt: 5.0e-4}
    # the PPE tolerance at l0 = 0.01 (l0_0.01 is rtol 1e-8)
    - {name: rtol_1e-3, resolution.l0: 0.01, time.dt: 1.0e-3, petsc.ppe_ksp_rtol: 1.0e-3}
    - {name: rtol_1e-4, resolution.l0: 0.01, time.dt: 1.0e-3, petsc.ppe_ksp_rtol: 1.0e-4}
    - {name: rtol_1e-6, resolution.l0: 0.01, time.dt: 1.0e-3, petsc.ppe_ksp_rtol: 1.0e-6}
    - {name: rtol_1e-10, resolution.l0: 0.01, time.dt: 1.0e-3, petsc.ppe_ksp_rtol: 1.0e-10}
    # dt at l0 = 0.01: fixed, and CFL-adaptive with Courant 0.1 ... 0.5 (dt at most 2e-3)
    - {name: dt_fixed_1e-3, resolution.l0: 0.01, time.mode: fixed, time.dt: 1.0e-3}
    - {name: cfl_0.1, resolution.l0: 0.01, time.mode: adaptive, time.dt: 2.0e-3, time.cfl: 0.1}
    - {name: cfl_0.2, resolution.l0: 0.01, time.mode: adaptive, time.dt: 2.0e-3, time.cfl: 0.2}
    - {name: cfl_0.3, resolution.l0: 0.01, time.mode: adaptive, time.dt: 2.0e-3, time.cfl: 0.3}
    - {name: cfl_0.5, resolution.l0: 0.01, time.mode: adaptive, time.dt: 2.0e-3, time.cfl: 0.5}
    # paddle (l0_0.01) vs the directly placed wave, on the full and on the shortened flume
    - {name: direct_short, case: ../t3_direct.yaml, resolution.l0: 0.01, time.dt: 1.0e-3}
    - {name: direct_full, case: ../t3_direct.yaml, resolution.l0: 0.01, time.dt: 1.0e-3, flume.bed: "[[0, 0], [7.0, 0], [15.0, 0.4]]"}
