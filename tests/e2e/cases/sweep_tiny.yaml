# A 4-run sweep of the spill case (2 resolutions x 2 PPE tolerances), a few seconds per run:
# the local-runner and Slurm tests.
sweep:
  name: tiny
  case: spill.yaml
  set: {time.end: 0.2, output.snapshot_interval: 0, output.monitor_every: 0}
  product:
    resolution.l0: [0.04, 0.03]
    petsc.ppe_ksp_rtol: [1.0e-6, 1.0e-8]
