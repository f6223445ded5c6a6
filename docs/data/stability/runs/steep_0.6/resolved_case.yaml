# Resolved case: every key with its value (defaults included).
# Loaded from: /work/main/cases/solitary_flat.yaml
case:
  name: "solitary_flat"
  description: "Solitary wave H/h = 0.2 travelling 20 h over constant depth (direct initialisation)"
fluid:
  density: 1000
  viscosity: 1e-06
  gravity: [0, -9.81]
# flume: expanded into walls 'bed', one fluid region and the domain [[-0.04, -0.04], [4.04, 0.35]]
# bed with the seawall: [[0, 0], [4, 0]]
flume:
  bed: [[0, 0], [4, 0]]
  wall_height: 0.25
water:
  depth: 0.1
seawall:
  type: none
  slope: 0.25333333333333335
  crest: [10.9, 0.256]
  crest_width: 0.048
  lee_run: 1.8
  toe: bed
  toe_level: 0.18
wave:
  type: solitary
  height: 0.06
  input_height: 0.06
  crest_x: 0.9
  time_origin_x: 0.9
resolution:
  l0: 0.01
  jitter: 0
  seed: 1
time:
  end: 2.1
  mode: adaptive
  dt: 0.001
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
  on_penetration: stop
  on_escape: remove
  wall_row: extrapolation
  clamp_negative_pressure: true
  wall_wet: proximity
  surface_gradient: first
  density_kernel: wendland
  wall_min_fluid: 2
probes:
  - name: "g0"
    type: gauge
    x: 0.9
  - name: "g1"
    type: gauge
    x: 1.4
  - name: "g2"
    type: gauge
    x: 1.9
  - name: "g3"
    type: gauge
    x: 2.4
  - name: "g4"
    type: gauge
    x: 2.9
  - name: "volume"
    type: volume
  - name: "ke"
    type: kinetic_energy
balance:
  interval: 50
  threshold: 1.05
output:
  dir: "/work/runs/s16/stability/runs/steep_0.6"
  snapshot_interval: 0.5
  timeseries_interval: 0.005
  monitor_every: 0
  fields: [velocity, pressure, density, volume, kind, gid, free_surface, owner_rank]
  compression: 0
  checkpoint_interval: 0
  checkpoint_wall_interval: 900
petsc: {}
