# Hydrostatic tank at rest (validation.md section 2): 1 m wide, 0.5 m deep water in a closed tank.
case:
  name: hydrostatic
  description: Water at rest in a 1 m x 0.5 m tank; pressure must stay rho g (h - y), particles still.
fluid: {density: 1000, viscosity: 1.0e-6, gravity: [0, -9.81]}
geometry:
  walls:
    - {name: tank, points: [[0, 0.8], [0, 0], [1, 0], [1, 0.8]], fluid_side: left}
  fluid:
    - {box: [[0, 0], [1, 0.5]]}
resolution: {l0: 0.02}
time: {end: 11.3, mode: adaptive, dt: 0.004, cfl: 0.2}
probes:
  - {name: pbottom, type: pressure, point: [0.5, 0.0]}
  - {name: energy, type: kinetic_energy}
  - {name: level, type: column_height, x: 0.5, width: 0.1}
  - {name: volume, type: volume}
output: {dir: out/hydrostatic, snapshot_interval: 1.0, timeseries_interval: 0.02, monitor_every: 200}
