case: {name: tiny_tank}
fluid: {density: 1000, viscosity: 1.0e-6, gravity: [0, -9.81]}
geometry:
  walls:
    - {name: tank, points: [[0, 0.5], [0, 0], [1, 0], [1, 0.5]], fluid_side: left}
  fluid:
    - {box: [[0, 0], [1, 0.3]]}
resolution: {l0: 0.05}
time: {end: 0.1, dt: 0.002, mode: fixed}
numerics: {regularisation_dt: -1.0e-3}
probes:
  - {name: pbottom, type: pressure, point: [0.5, 0.0]}
output: {dir: out/tiny}
