# Stability at the extremes (docs/stability.md): each run one extreme, short and coarse unless the
# extreme is the resolution. Run and judge:
#   python3 -m cpmflume sweep run cases/sweeps/stability.yaml --parallel 2
#   python3 -m cpmflume stability out/sweeps/stability/runs/*
sweep:
  name: stability
  case: ../t2_direct.yaml
  set: {output.monitor_every: 0, output.snapshot_interval: 0.5}
  runs:
    # steep solitary waves on a flat bed (h = 0.1 m, 10 particles deep), up to and past breaking
    - {name: steep_0.1, case: ../solitary_flat.yaml, resolution.l0: 0.01, wave.height: 0.01, wave.crest_x: 1.2}   # a longer wave: its tail must fit
    - {name: steep_0.2, case: ../solitary_flat.yaml, resolution.l0: 0.01, wave.height: 0.02}
    - {name: steep_0.3, case: ../solitary_flat.yaml, resolution.l0: 0.01, wave.height: 0.03}
    - {name: steep_0.4, case: ../solitary_flat.yaml, resolution.l0: 0.01, wave.height: 0.04}
    - {name: steep_0.5, case: ../solitary_flat.yaml, resolution.l0: 0.01, wave.height: 0.05}
    - {name: steep_0.6, case: ../solitary_flat.yaml, resolution.l0: 0.01, wave.height: 0.06}
    # a violent impact on a vertical wall (S5), zero freeboard (T3), a submerged crest (h0 0.30 > 0.256)
    - {name: vertical_impact, resolution.l0: 0.02, time.dt: 2.0e-3, seawall.slope: vertical}
    - {name: zero_freeboard, case: ../t3_direct.yaml, resolution.l0: 0.02, time.dt: 2.0e-3}
    - {name: submerged, case: ../t3_direct.yaml, resolution.l0: 0.02, time.dt: 2.0e-3, water.depth: 0.30, flume.bed: "[[0, 0], [7.0, 0], [15.0, 0.4]]"}   # the longer wave in deeper water needs the full flume
    # resolution: very coarse, and fine for a short run
    - {name: coarse_0.02, resolution.l0: 0.02, time.dt: 2.0e-3}
    - {name: fine_0.0025, resolution.l0: 0.0025, time.dt: 2.5e-4, time.end: 0.1}
    # dt: adaptive at Courant 0.5, and fixed above the bound (warned, counted)
    - {name: adaptive_cfl_0.5, resolution.l0: 0.02, time.dt: 5.0e-3, time.cfl: 0.5}
    - {name: fixed_above_cfl, resolution.l0: 0.02, time.mode: fixed, time.dt: 5.0e-3}
    # a few particles on a dry slope, and 1000 s of still water
    - {name: splash, case: ../../tests/e2e/cases/splash.yaml}
    - {name: still_1000s, case: ../hydrostatic.yaml, resolution.l0: 0.05, time.dt: 5.0e-3, time.end: 1000, output.snapshot_interval: 100, output.timeseries_interval: 1.0}
