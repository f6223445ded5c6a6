# A solitary wave placed directly (method.md section 8) in a flat flume, for validation.md section 4:
# after travelling 20 h the crest should keep its height (loss < 3-5%) and travel at c = sqrt(g (h + H))
# (1-2%; at H/h = 0.2 the first-order celerity is itself only O(eps) accurate).
# Default: h = 0.1 m, H = 0.02 m, l0 = 0.002 (10 particles across H). The suite runs it at l0 = 0.005.
case:
  name: solitary_flat
  description: "Solitary wave H/h = 0.2 travelling 20 h over constant depth (direct initialisation)"
flume:
  bed: [[0, 0], [4.0, 0]]
  wall_height: 0.25
water:
  depth: 0.1
wave:
  type: solitary
  height: 0.02
  crest_x: 0.9
  time_origin_x: 0.9
resolution:
  l0: 0.002
time:
  end: 2.1          # 20 h = 2 m at c = 1.085 m/s takes 1.84 s; the crest passes g4 (x = 2.9) then
  mode: adaptive
  dt: 1.0e-3
  cfl: 0.2
numerics:
  hyperviscosity: 1.0e-3  # as in the seawall cases, whose wave propagation this case validates (docs/seawall.md section 5)
probes:
  - {name: g0, type: gauge, x: 0.9}
  - {name: g1, type: gauge, x: 1.4}
  - {name: g2, type: gauge, x: 1.9}
  - {name: g3, type: gauge, x: 2.4}
  - {name: g4, type: gauge, x: 2.9}
  - {name: volume, type: volume}
  - {name: ke, type: kinetic_energy}
output:
  dir: out/solitary_flat
  snapshot_interval: 0.2
  timeseries_interval: 0.005
  monitor_every: 100
