# First-mode standing wave (validation.md section 5): tank L = 1 m, depth h = 0.5 m, initial
# surface eta = a cos(pi x / L) with k a = 0.1 (a = 0.0318 m), at rest. Linear theory:
# omega^2 = g k tanh(k h), k = pi / L, so T = 1.1818 s. Six periods; the probe mode1 is the first
# mode's amplitude over the whole surface (docs/validation.md section 4: `cpmflume sloshing`).
case:
  name: sloshing
  description: First-mode sloshing in a 1 m x 0.5 m tank, k a = 0.1; period against linear theory, amplitude decay per period.
fluid: {density: 1000, viscosity: 1.0e-6, gravity: [0, -9.81]}
geometry:
  walls:
    - {name: tank, points: [[0, 0.8], [0, 0], [1, 0], [1, 0.8]], fluid_side: left}
  fluid:
    - {box: [[0, 0], [1, 0.5]], wave: {amplitude: 0.0318, mode: 1}}
resolution: {l0: 0.02}
time: {end: 7.2, mode: adaptive, dt: 0.004, cfl: 0.2}
probes:
  - {name: left, type: column_height, x: 0.02, width: 0.02}
  - {name: right, type: column_height, x: 0.98, width: 0.02}
  - {name: energy, type: kinetic_energy}
  - {name: mode1, type: surface_mode, x_min: 0, x_max: 1, mode: 1}
  - {name: volume, type: volume}
output: {dir: out/sloshing, snapshot_interval: 0.2, timeseries_interval: 0.01, monitor_every: 200}
