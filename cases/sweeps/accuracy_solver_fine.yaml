# Speed/accuracy study (docs/accuracy-vs-cost.md section 2.1), the PPE tolerance at l0 = 0.01:
# does the finding at l0 = 0.02 (no effect of -ppe_ksp_rtol down to 1e-3) hold at a finer
# resolution? T3 on S1, dt = 1e-3 (as accuracy_resolution.yaml's l0_0.01), to t = 12 s. Session 8
# ran rtol_1e-4 only, with build e816ac8, and measured it against accuracy_resolution's l0_0.01,
# which is this sweep's rtol_1e-8 but for the BoomerAMG defaults of its time (Falgout and classical
# interpolation where e816ac8 has HMIS, ext+i and P_max 4; both set the AMG up on the whole matrix,
# so a later build repeats the pair with -ppe_pc_drop_tol 0; the answer is the converged one at
# the same rtol either way):
#   python3 -m cpmflume sweep run cases/sweeps/accuracy_solver_fine.yaml --only rtol_1e-4
#   python3 -m cpmflume sweep accuracy cases/sweeps/accuracy_solver_fine.yaml \
#       --reference docs/data/accuracy/resolution/runs/l0_0.01 \
#       --columns g22.eta,p7.pdyn,overtopping.volume --time-column t_lab --cost ppe_iterations
# About 30-40 min a run on 1 rank on session 8's machine, sharing it. Session 9 ran rtol_1e-8
# and rtol_1e-6 with one build (two runs at once, 1 rank each), so that the two converged runs
# (this rtol_1e-8 and accuracy_resolution's l0_0.01, different builds and AMG settings) measure
# how far the splash amplifies round-off, the floor under any tolerance's effect:
#   python3 -m cpmflume sweep run cases/sweeps/accuracy_solver_fine.yaml --only rtol_1e-8,rtol_1e-6 --parallel 2
#   python3 -m cpmflume sweep accuracy cases/sweeps/accuracy_solver_fine.yaml --reference rtol_1e-8 ...
sweep:
  name: accuracy_solver_fine
  case: ../t3.yaml
  set:
    time.end: 12.0
    resolution.l0: 0.01
    time.dt: 1.0e-3
    output.snapshot_interval: 0
    output.timeseries_interval: 0.01
    output.monitor_every: 0
  runs:
    - {name: rtol_1e-4, petsc.ppe_ksp_rtol: 1.0e-4}
    - {name: rtol_1e-6, petsc.ppe_ksp_rtol: 1.0e-6}
    - {name: rtol_1e-8, petsc.ppe_ksp_rtol: 1.0e-8}
