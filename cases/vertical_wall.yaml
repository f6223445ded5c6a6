# T2's wave on a vertical seawall (S5): the violent impact case. The same flume as t2.yaml with
# seawall.slope: vertical; coarse setting -set resolution.l0=0.01 -set time.dt=1e-3.
case:
  name: vertical_wall
  description: "Solitary wave h0 = 0.22 m, H0 = 0.0638 m on a vertical seawall (S5)"
flume:
  bed: [[0, 0], [7.0, 0], [15.0, 0.4]]
  wall_height: 0.6
water:
  depth: 0.22
seawall:
  type: section
  slope: vertical
  crest: [10.9, 0.256]
  crest_width: 0.048
  lee_run: 1.8
wave:
  type: paddle
  height: 0.0638
  time_origin_x: 5.9
resolution:
  l0: 0.005
time:
  end: 16.61
  mode: adaptive
  dt: 5.0e-4
  cfl: 0.2
numerics:
  packing:
    iterations: 4000    # the fill packed next to the beach and the wall before t = 0 (docs/seawall.md section 7)
  hyperviscosity: 1.0e-3  # holds the shallow water next to the wall still until the wave comes (same section)
probes:
  - {name: g1, type: gauge, x: 5.9}
  - {name: g22, type: gauge, x: 10.462}
  - {name: g40, type: gauge, x: 11.12}
  - {name: pw1, type: pressure, face: seaward, fraction: 0.25}
  - {name: pw2, type: pressure, face: seaward, fraction: 0.5}
  - {name: pw3, type: pressure, face: seaward, fraction: 0.75}
  - {name: seaward, type: force, face: seaward}
  - {name: lee, type: force, face: lee}
  - {name: overtopping, type: overtopping}
  - {name: volume, type: volume}
output:
  dir: out/vertical_wall
  snapshot_interval: 0.25
  timeseries_interval: 0.01
  monitor_every: 100
