# Resolved case: every key with its value (defaults included).
# Loaded from: /work/runs/s22/short/short.yaml
case:
  name: "paddle_short"
  description: "T2's paddle wave in a 2.5 m flat flume: the crest at 1 m"
fluid:
  density: 1000
  viscosity: 1e-06
  gravity: [0, -9.81]
# flume: expanded into walls 'bed' and 'paddle', one fluid region and the domain [[-0.14, -0.08], [2.58, 0.6799999999999999]]
# bed with the seawall: [[0, 0], [2.5, 0]]
flume:
  bed: [[0, 0], [2.5, 0]]
  wall_height: 0.6
water:
  depth: 0.22
seawall:
  type: none
  slope: 0.25333333333333335
  crest: [10.9, 0.256]
  crest_width: 0.048
  lee_run: 1.8
  toe: bed
  toe_level: 0.18
wave:
  type: paddle
  height: 0.0638
  input_height: 0.0638
  time_origin_x: 5.9
resolution:
  l0: 0.02
  jitter: 0
  seed: 1
time:
  end: 2.2
  mode: adaptive
  dt: 5e-04
  cfl: 0.2
  cfl_max: 0.25
  on_cfl_breach: warn
numerics:
  weight: mps
  support_ratio: 3.1
  density_ratio: 2.1
  arc_radius_ratio: 1
  wet_sector_shrink_deg: 15
  source: mixed
  density_weight: 0.01
  artificial_viscosity: 0
  hyperviscosity: 0.001
  regularisation_dt: 0.001
  dry_wall_surface: true
  min_neighbors: 6
  rcond_min: 1e-06
  stencil_fallback_limit: 0.01
  shifting:
    enabled: true
    scaling: step
    coefficient: 0.05
    max_fraction: 0.05
    surface_tangential: true
  packing:
    iterations: 0
    tolerance: 1e-05
    volumes: true
  collision:
    enabled: true
    distance_ratio: 0.8
    restitution: 0.2
    per_second: true
  on_penetration: stop
  on_escape: remove
  wall_row: extrapolation
  clamp_negative_pressure: true
  wall_wet: proximity
  surface_gradient: first
  density_kernel: wendland
  wall_min_fluid: 2
  sparse_surface_density: 0.7
probes:
  - name: "x1"
    type: gauge
    x: 1
  - name: "collisions_ke"
    type: kinetic_energy
balance:
  interval: 50
  threshold: 1.05
output:
  dir: "/work/runs/s22/short/dt5e-4_reg"
  snapshot_interval: 0
  timeseries_interval: 0.005
  monitor_every: 500
  fields: [velocity, pressure, density, volume, kind, gid, free_surface, owner_rank]
  compression: 0
  checkpoint_interval: 0
  checkpoint_wall_interval: 900
petsc: {}
