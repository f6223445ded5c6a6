# Run-up of a solitary wave on a plane 1:19.85 beach (Synolakis 1987): H/h = 0.0185, h = 0.3 m.
# Synolakis' run-up law for non-breaking waves, R/h = 2.831 sqrt(cot beta) (H/h)^(5/4), gives
# R/h = 0.0865 (R = 2.6 cm). The crest starts half a wavelength (eta = 5% of H, arccosh(sqrt(20))/k
# = 5.55 m) seaward of the toe, as in Synolakis' runs, and the flume starts where the wave's eta
# is below 1% of H (7.62 m seaward of the crest: k = 0.393 /m, the wave is long). H is 5.6 mm:
# l0 = 0.001 puts 5.6 particles across it, which is expensive (4.87 m^2 of water: about 4.9 M
# particles; 1.2 M at l0 = 0.002); -set resolution.l0=0.003 runs a screening version (0.54 M).
case:
  name: runup_beach
  description: "Solitary wave H/h = 0.0185 running up a 1:19.85 plane beach (Synolakis 1987)"
flume:
  # flat bed to the toe, then 1:19.85 up to z = 0.45
  bed: [[0, 0], [13.25, 0], [22.18, 0.45]]
  wall_height: 0.5
water:
  depth: 0.3
wave:
  type: solitary
  height: 0.00555
  crest_x: 7.7
  time_origin_x: 7.7
resolution:
  l0: 0.001
time:
  end: 14.0
  mode: adaptive
  dt: 1.0e-3
  cfl: 0.2
numerics:
  packing:
    iterations: 4000    # the fill packed next to the beach and the wall before t = 0 (docs/seawall.md section 7)
  hyperviscosity: 1.0e-3  # holds the shallow water next to the wall still until the wave comes (same section)
probes:
  - {name: g_toe, type: gauge, x: 13.25}
  - {name: runup, type: runup}
  - {name: volume, type: volume}
output:
  dir: out/runup_beach
  snapshot_interval: 0.5
  timeseries_interval: 0.01
  monitor_every: 200
