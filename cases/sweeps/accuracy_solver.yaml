# Speed/accuracy study (docs/accuracy-vs-cost.md), part 2: the PPE tolerance and the time step, at
# the screening resolution l0 = 0.02 (T3 on S1), each against the tightest setting of its own
# series, so that the error is the knob's and not the resolution's:
#   python3 -m cpmflume sweep run cases/sweeps/accuracy_solver.yaml --parallel 2
#   python3 -m cpmflume sweep accuracy cases/sweeps/accuracy_solver.yaml --reference rtol_1e-10 \
#       --columns g22.eta,p7.pdyn,overtopping.volume --time-column t_lab --table-dir out/acc_rtol
#   python3 -m cpmflume sweep accuracy cases/sweeps/accuracy_solver.yaml --reference dt_fixed_5e-4 \
#       --columns g22.eta,p7.pdyn,overtopping.volume --time-column t_lab --table-dir out/acc_dt
# (each table lists every run; read the rows of its series). The runs end at t = 12 s (the T3
# overtopping is over by 10.3 s): 2-4 min each on 1 rank on session 7's machine, dt_fixed_5e-4 16 min. The base is the cases' own setting:
# rtol 1e-8, CFL-adaptive with Courant 0.2 and dt at most 2e-3 (= rtol_1e-8 = cfl_0.2).
sweep:
  name: accuracy_solver
  case: ../t3.yaml
  set:
    time.end: 12.0
    resolution.l0: 0.02
    time.dt: 2.0e-3
    output.snapshot_interval: 0
    output.timeseries_interval: 0.01
    output.monitor_every: 0
  runs:
    # the PPE tolerance (-ppe_ksp_rtol)
    - {name: rtol_1e-3, petsc.ppe_ksp_rtol: 1.0e-3}
    - {name: rtol_1e-4, petsc.ppe_ksp_rtol: 1.0e-4}
    - {name: rtol_1e-6, petsc.ppe_ksp_rtol: 1.0e-6}
    - {name: rtol_1e-8, petsc.ppe_ksp_rtol: 1.0e-8}
    - {name: rtol_1e-10, petsc.ppe_ksp_rtol: 1.0e-10}
    # the time step: fixed, and CFL-adaptive with Courant 0.1 ... 0.5 (dt at most 4e-3)
    - {name: dt_fixed_5e-4, time.mode: fixed, time.dt: 5.0e-4}
    - {name: dt_fixed_2e-3, time.mode: fixed, time.dt: 2.0e-3}
    - {name: cfl_0.1, time.mode: adaptive, time.dt: 4.0e-3, time.cfl: 0.1}
    - {name: cfl_0.2, time.mode: adaptive, time.dt: 4.0e-3, time.cfl: 0.2}
    - {name: cfl_0.3, time.mode: adaptive, time.dt: 4.0e-3, time.cfl: 0.3}
    - {name: cfl_0.5, time.mode: adaptive, time.dt: 4.0e-3, time.cfl: 0.5}
