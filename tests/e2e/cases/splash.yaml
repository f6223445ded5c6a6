# Stability at the extremes: an isolated splash of 9 particles (3 x 3 at l0 = 0.02) dropped on a
# dry 1:2.4 slope; it slides down as a thin film onto a flat run-out and off its open end.
case: {name: splash, description: "A few particles on a dry slope (thin film and isolated particles)"}
geometry:
  walls:
    - {name: slope, points: [[0, 0.6], [0, 0.5], [1.2, 0.0], [1.6, 0.0]], fluid_side: left}
  fluid:
    - {box: [[0.3, 0.45], [0.36, 0.51]]}
  domain: [[-0.1, -0.15], [1.7, 0.7]]
resolution: {l0: 0.02}
time: {end: 1.5, mode: adaptive, dt: 0.002, cfl: 0.2}
probes:
  - {name: volume, type: volume}
  - {name: ke, type: kinetic_energy}
output: {dir: out/splash, snapshot_interval: 0.1, timeseries_interval: 0, monitor_every: 0}
