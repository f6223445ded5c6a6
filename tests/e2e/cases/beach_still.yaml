# Constructed shoreline: still water on a 1:10 plane beach. The run-up probe must read the
# still-water shoreline (0 within the lattice's resolution) and stay there.
case: {name: beach_still, description: "Still water on a 1:10 plane beach (run-up probe check)"}
flume: {bed: [[0, 0], [0.6, 0], [2.6, 0.2]], wall_height: 0.3}
water: {depth: 0.1}
probes:
  - {name: runup, type: runup}
  - {name: g, type: gauge, x: 1.2}
  - {name: volume, type: volume}
resolution: {l0: 0.01}
time: {end: 0.6, mode: adaptive, dt: 0.002, cfl: 0.2}
output: {dir: out/beach_still, snapshot_interval: 0, timeseries_interval: 0.02, monitor_every: 0}
