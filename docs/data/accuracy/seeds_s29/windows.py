"""The jittered tank's kinetic energy against linear wave theory (cpmflume.validation.SurfaceWaves)
over consecutive windows: per run, KE / theory's over each window; then, per variant (the run
directory's name up to "_s"), the median over its seeds.
Usage: /usr/bin/python3 windows.py EDGES RUN...   (EDGES: comma-separated times, e.g. 0.2,1,2,4,6,8)"""
import collections
import os
import re
import statistics
import sys

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "../../../../python"))
from cpmflume import load_run  # noqa: E402
from cpmflume.validation import SurfaceWaves  # noqa: E402

edges = [float(x) for x in sys.argv[1].split(",")]
windows = list(zip(edges[:-1], edges[1:]))
head = " | ".join(f"{a:g}-{b:g} s" for a, b in windows)
print(f"| run | {head} |\n|---|" + "---|" * len(windows))
by_variant = collections.defaultdict(list)
for d in sys.argv[2:]:
    name = os.path.basename(d.rstrip("/"))
    r = load_run(d)
    waves = SurfaceWaves(r.snapshot(0), r.summary["l0"], 1.0, 0.5)
    t, ke = r.series["t"], r.series["energy.ke"]
    ratios = []
    for a, b in windows:
        m = (t >= a) & (t <= b)
        ratios.append(ke[m].mean() / waves.mean_kinetic_energy(a, b) if m.any() else float("nan"))
    by_variant[re.sub(r"_s\d+$", "", name)].append(ratios)
    print(f"| {name} | " + " | ".join(f"{x:.2f}" for x in ratios) + " |")
print(f"\n| variant, median over seeds | {head} |\n|---|" + "---|" * len(windows))
for v, rows in by_variant.items():
    print(f"| {v} ({len(rows)} seeds) | " + " | ".join(f"{statistics.median(c):.2f}" for c in zip(*rows)) + " |")
