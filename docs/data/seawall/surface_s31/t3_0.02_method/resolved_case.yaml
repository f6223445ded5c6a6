# Resolved case: every key with its value (defaults included).
# Loaded from: /work/main/cases/t3.yaml
case:
  name: "t3"
  description: "Solitary wave h0 = 0.256 m, H0 = 0.0589 m on the S1 seawall (Hsiao & Lin 2010, CPM paper)"
fluid:
  density: 1000
  viscosity: 1e-06
  gravity: [0, -9.81]
# flume: expanded into walls 'bed' and 'paddle', one fluid region and the domain [[-0.14, -0.08], [15.08, 0.6799999999999999]]
# bed with the seawall: [[0, 0], [7, 0], [10.59999999999951, 0.17999999999997562], [10.9, 0.256], [10.948, 0.256], [11.044770642201835, 0.20223853211009213], [15, 0.4]]
flume:
  bed: [[0, 0], [7, 0], [15, 0.4]]
  wall_height: 0.6
water:
  depth: 0.256
seawall:
  type: section
  slope: 0.253333333333
  crest: [10.9, 0.256]
  crest_width: 0.048
  lee_run: 1.8
  toe: bed
  toe_level: 0.18
wave:
  type: paddle
  height: 0.0589
  input_height: 0.0589
  time_origin_x: 5.9
resolution:
  l0: 0.02
  jitter: 0
  seed: 1
time:
  end: 10
  mode: adaptive
  dt: 0.002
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
  regularisation_dt: 0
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
    iterations: 4000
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
  surface_distance_ratio: 0
probes:
  - name: "g1"
    type: gauge
    x: 5.9
  - name: "g3"
    type: gauge
    x: 7.6
  - name: "g22"
    type: gauge
    x: 10.462
  - name: "g28"
    type: gauge
    x: 10.732
  - name: "g37"
    type: gauge
    x: 11.005
  - name: "g38"
    type: gauge
    x: 11.024
  - name: "g39"
    type: gauge
    x: 11.045
  - name: "g40"
    type: gauge
    x: 11.12
  - name: "p1"
    type: pressure
    face: "seaward"
    fraction: 0.1  # at [10.629999999999558, 0.18759999999997806]
  - name: "p3"
    type: pressure
    face: "seaward"
    fraction: 0.33333  # at [10.699998999999673, 0.20533307999998376]
  - name: "p6"
    type: pressure
    face: "seaward"
    fraction: 0.66667  # at [10.800000999999837, 0.2306669199999919]
  - name: "p7"
    type: pressure
    face: "seaward"
    fraction: 0.76667  # at [10.830000999999886, 0.2382669199999943]
  - name: "p11"
    type: pressure
    face: "lee"
    x: 11.01  # at [11.01, 0.2215555555555559]
  - name: "p12"
    type: pressure
    face: "lee"
    x: 11.02  # at [11.02, 0.21600000000000047]
  - name: "seaward"
    type: force
    face: "seaward"  # [[10.59999999999951, 0.17999999999997562], [10.9, 0.256]]
  - name: "lee"
    type: force
    face: "lee"  # [[10.948, 0.256], [11.044770642201835, 0.20223853211009213]]
  - name: "overtopping"
    type: overtopping
    x: 10.948
  - name: "volume"
    type: volume
  - name: "ke"
    type: kinetic_energy
balance:
  interval: 50
  threshold: 1.05
output:
  dir: "t3_0.02_method"
  snapshot_interval: 0
  timeseries_interval: 0.01
  monitor_every: 0
  fields: [velocity, pressure, density, volume, kind, gid, free_surface, owner_rank]
  compression: 0
  checkpoint_interval: 0
  checkpoint_wall_interval: 900
petsc: {}
