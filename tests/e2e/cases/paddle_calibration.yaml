# Calibration mode: the paddle's input height is adjusted until the crest at gauge gc (x = 1.2) is within
# 1% of the target H. A flat 2.4 m flume, h = 0.1 m, H = 0.03 m, l0 = 0.01 (3 particles across H: the calibration makes up for the coarse crest).
case: {name: paddle_calibration, description: "Goring paddle with crest calibration at x = 1.2 m"}
flume: {bed: [[0, 0], [2.4, 0]], wall_height: 0.2}
water: {depth: 0.1}
wave:
  type: paddle
  height: 0.03
  time_origin_x: 1.2
  calibration: {gauge: gc, tolerance: 0.01, max_iterations: 5}
resolution: {l0: 0.01}
time: {end: 0.5, mode: adaptive, dt: 0.002, cfl: 0.2}
probes:
  - {name: gc, type: gauge, x: 1.2}
  - {name: volume, type: volume}
output: {dir: out/paddle_calibration, snapshot_interval: 0, timeseries_interval: 0.01, monitor_every: 0}
