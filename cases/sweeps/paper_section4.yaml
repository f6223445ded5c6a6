# The CPM paper's section 4 parametric study: 8 solitary waves (group 1: h0 = 0.22 m, T4 T5 T2 T6;
# group 2: h0 = 0.256 m, T7 T3 T8 T9) x 5 seaward sections (S1 = 0.25, S2 = 0.5, S3 = 1, S4 = 2,
# S5 = vertical; the toe slides on the 1:20 beach), 40 runs named t4_S1 ... t9_S5. S1 is the cases'
# own 0.2533 (= 0.076 / 0.300, the toe exactly at P2), which the paper rounds to 0.25.
# The paper ran l0 = 0.005; the sweep's default is the coarse l0 = 0.02 (7,361 particles for T2,
# about 8,400 steps): measured 14-15 min per run on 1 rank with two runs side by side on the
# otherwise quiet session 5 machine, so the 40 runs take about 5 h (docs/parametric-study.md). Change the
# resolution for every run by editing set:, then
#   python3 -m cpmflume sweep run cases/sweeps/paper_section4.yaml --parallel 2
sweep:
  name: paper_section4
  case: ../t2.yaml
  set:
    resolution.l0: 0.02
    time.dt: 2.0e-3
    output.snapshot_interval: 0.5
    output.monitor_every: 0
  product:
    case: [../t4.yaml, ../t5.yaml, ../t2.yaml, ../t6.yaml, ../t7.yaml, ../t3.yaml, ../t8.yaml, ../t9.yaml]
    seawall.slope:
      - {name: S1, set: {seawall.slope: 0.253333333333}}
      - {name: S2, set: {seawall.slope: 0.5}}
      - {name: S3, set: {seawall.slope: 1}}
      - {name: S4, set: {seawall.slope: 2}}
      - {name: S5, set: {seawall.slope: vertical}}
