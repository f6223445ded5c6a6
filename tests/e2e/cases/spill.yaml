# Constructed accounting case: a water column surges over a low weir at x = 1.2 and off the open
# end of the floor at x = 2.0, where particles leave the domain and are removed.
case: {name: spill, description: "Dam break over a weir and off an open end (overtopping and removal accounting)"}
geometry:
  walls:
    - {name: floor, points: [[0, 0.8], [0, 0], [1.2, 0], [1.2, 0.06], [1.3, 0.06], [1.3, 0], [2.0, 0]], fluid_side: left}
  fluid:
    - {box: [[0, 0], [0.4, 0.5]]}
  domain: [[-0.1, -0.15], [2.1, 0.9]]
resolution: {l0: 0.02}
time: {end: 2.2, mode: adaptive, dt: 0.002, cfl: 0.2}
probes:
  - {name: weir, type: overtopping, x: 1.3}
  - {name: volume, type: volume}
output: {dir: out/spill, snapshot_interval: 0, timeseries_interval: 0, monitor_every: 0}
