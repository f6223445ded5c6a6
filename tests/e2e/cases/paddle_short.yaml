# T2's paddle wave (h0 = 0.22 m, H0 = 0.0638 m, cases/t2.yaml) in a 2.5 m flat flume, run until the
# crest has passed x = 1 m: the generated wave's height in 1,400 particles at l0 = 0.02. The time
# step's effect on it is the collisions' (docs/accuracy-vs-cost.md 2.2), and this reproduces the
# full flume's crest at 1 m to 0.02% (0.05979 against 0.05980 m at dt 1e-3).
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
time: {end: 2.2, mode: adaptive, dt: 2.0e-3, cfl: 0.2}
numerics:
  hyperviscosity: 1.0e-3
probes:
  - {name: x1, type: gauge, x: 1.0}
  - {name: volume, type: volume}
output: {dir: out/paddle_short, snapshot_interval: 0, timeseries_interval: 0.005, monitor_every: 500}
