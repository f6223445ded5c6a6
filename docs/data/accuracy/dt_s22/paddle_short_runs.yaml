case: {name: paddle_short, description: "T2's paddle wave in a 2.5 m flat flume: the crest at 1 m"}
flume:
  bed: [[0, 0], [2.5, 0]]
  wall_height: 0.6
water:
  depth: 0.22
wave:
  type: paddle
  height: 0.0638
  time_origin_x: 5.9
resolution: {l0: 0.02}
time: {end: 2.2, mode: adaptive, dt: 1.0e-3, cfl: 0.2}
numerics:
  hyperviscosity: 1.0e-3
probes:
  - {name: x1, type: gauge, x: 1.0}
  - {name: collisions_ke, type: kinetic_energy}
output: {dir: out/short, snapshot_interval: 0, timeseries_interval: 0.005, monitor_every: 500}
