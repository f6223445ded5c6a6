# Run-up of a solitary wave on a plane 1:19.85 beach (Synolakis 1987): H/h = 0.0185, h = 0.3 m.
# Synolakis' run-up law for non-breaking waves, R/h = 2.831 sqrt(cot beta) (H/h)^(5/4), gives
# R/h = 0.0865 (R = 2.6 cm). H is 5.6 mm: l0 = 0.001 puts 5.6 particles across it, which is
# expensive (2.69 m^2 of water: about 2.7 M particles; 0.67 M at l0 = 0.002);
# -set resolution.l0=0.003 runs a screening version (about 0.3 M).
case:
  name: runup_beach
  description: "Solitary wave H/h = 0.0185 running up a 1:19.85 plane beach (Synolakis 1987)"
flume:
  # flat bed to the toe, then 1:19.85 up to z = 0.45
  bed: [[0, 0], [6.0, 0], [14.93, 0.45]]
  wall_height: 0.5
water:
  depth: 0.3
wave:
  type: solitary
  height: 0.00555
  crest_x: 3.0
  time_origin_x: 3.0
resolution:
  l0: 0.001
time:
  end: 9.0
  mode: adaptive
  dt: 1.0e-3
  cfl: 0.2
probes:
  - {name: g_toe, type: gauge, x: 6.0}
  - {name: runup, type: runup}
  - {name: volume, type: volume}
output:
  dir: out/runup_beach
  snapshot_interval: 0.5
  timeseries_interval: 0.01
  monitor_every: 200
