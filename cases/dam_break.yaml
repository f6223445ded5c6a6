# Dam break (Martin & Moyce 1952; validation.md section 3): a water column of width a = 1 m and
# height 2a released at t = 0 onto a dry floor in a 4 m wide tank (the geometry of PySPH's
# dam_break_2d, so the two codes can be compared side by side at the same a / l0).
case:
  name: dam_break
  description: Martin & Moyce dam break, a = 1 m, column 1 m x 2 m, tank 4 m wide.
fluid: {density: 1000, viscosity: 1.0e-6, gravity: [0, -9.81]}
geometry:
  walls:
    - {name: tank, points: [[0, 3], [0, 0], [4, 0], [4, 3]], fluid_side: left}
  fluid:
    - {box: [[0, 0], [1, 2]]}
resolution: {l0: 0.02}
time: {end: 0.75, mode: adaptive, dt: 0.002, cfl: 0.2}
probes:
  - {name: front, type: front, direction: +x, origin: 0.0}
  - {name: column, type: column_height, x: 0.02, width: 0.04}
  - {name: pwall, type: pressure, point: [4.0, 0.1]}
  - {name: energy, type: kinetic_energy}
  - {name: volume, type: volume}
output: {dir: out/dam_break, snapshot_interval: 0.05, timeseries_interval: 0.005, monitor_every: 100}
