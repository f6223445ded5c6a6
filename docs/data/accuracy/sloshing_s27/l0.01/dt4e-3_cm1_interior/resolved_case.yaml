# Resolved case: every key with its value (defaults included).
# Loaded from: /work/main/cases/sloshing.yaml
case:
  name: "sloshing"
  description: "First-mode sloshing in a 1 m x 0.5 m tank, k a = 0.1; period against linear theory, amplitude decay per period."
fluid:
  density: 1000
  viscosity: 1e-06
  gravity: [0, -9.81]
geometry:
  walls:
    - name: "tank"
      points: [[0, 0.8], [0, 0], [1, 0], [1, 0.8]]
      fluid_side: left
  fluid:
    - box: [[0, 0], [1, 0.5]]
      wave:
        amplitude: 0.0318
        mode: 1
  # domain not given: the bounding box of walls and fluid grown by 4 l0, here [[-0.04, -0.04], [1.04, 0.8400000000000001]]
resolution:
  l0: 0.01
  jitter: 0
  seed: 1
time:
  end: 7.2
  mode: adaptive
  dt: 0.004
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
  hyperviscosity: 0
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
  - name: "left"
    type: column_height
    x: 0.02
    width: 0.02
  - name: "right"
    type: column_height
    x: 0.98
    width: 0.02
  - name: "energy"
    type: kinetic_energy
  - name: "mode1"
    type: surface_mode
    x_min: 0
    x_max: 1
    mode: 1
  - name: "volume"
    type: volume
balance:
  interval: 50
  threshold: 1.05
output:
  dir: "../L01/dt4e-3_cm1_interior"
  snapshot_interval: 0
  timeseries_interval: 0.005
  monitor_every: 200
  fields: [velocity, pressure, density, volume, kind, gid, free_surface, owner_rank]
  compression: 0
  checkpoint_interval: 0
  checkpoint_wall_interval: 900
petsc: {}
