"""The incident crest (0.1 s windowed peak, cpmflume.seawall.windowed_peak) at every gauge of T2 runs
that have it, up to t = 6 s (before the reflection from the seawall comes back).
Usage: PYTHONPATH=python /usr/bin/python3 docs/data/accuracy/dt_s21/gauge_crests.py RUN [RUN ...]"""
import os
import sys

from cpmflume.run import read_series
from cpmflume.seawall import windowed_peak

GAUGES = ["x1", "x2", "x3", "x4", "x5", "g1", "g3"]
print(f"{'run':44s} " + " ".join(f"{g:>8s}" for g in GAUGES))
for d in sys.argv[1:]:
    f = os.path.join(d, "timeseries.csv")
    s = read_series(f)
    w = s["t"] <= 6.0
    cells = [f"{windowed_peak(s['t'][w], s[g + '.eta'][w], 0.1):8.5f}" if g + ".eta" in s else f"{'-':>8s}" for g in GAUGES]
    print(f"{d.rstrip('/').split('/')[-1]:44s} " + " ".join(cells))
