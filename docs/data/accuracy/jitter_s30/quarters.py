"""Per run of the jittered tank: the mean kinetic energy of the first and the last quarter (validation.md's
"bounded and decaying"), their ratio, the same ratio for linear wave theory of the run's own initial
surface (cpmflume.validation.SurfaceWaves), KE over the theory's over 0.2-1 s and over the last
quarter; then the medians per variant (the run directory's name up to "_s").
Usage: /usr/bin/python3 quarters.py RUN..."""
import collections
import os
import re
import statistics
import sys

import numpy as np
sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "../../../../python"))
from cpmflume import load_run
from cpmflume.validation import SurfaceWaves
by = collections.defaultdict(list)
print("| run | KE q1 | KE q4 | q4/q1 | theory q4/q1 | 0.2-1 s / theory | q4 / theory |")
print("|---|---|---|---|---|---|---|")
for d in sys.argv[1:]:
    name = os.path.basename(d.rstrip("/"))
    r = load_run(d)
    l0 = r.summary["l0"]
    w = SurfaceWaves(r.snapshot(0), l0, 1.0, 0.5)
    t, ke = r.series["t"], r.series["energy.ke"]
    T = t[-1]; n = len(ke)
    q1, q4 = ke[: n // 4].mean(), ke[-(n // 4):].mean()
    tq1, tq4 = w.mean_kinetic_energy(t[0], t[n // 4 - 1]), w.mean_kinetic_energy(t[-(n // 4)], T)
    m = (t >= 0.2) & (t <= 1)
    e1 = ke[m].mean() / w.mean_kinetic_energy(0.2, 1.0)
    row = [q1, q4, q4 / q1, tq4 / tq1, e1, q4 / tq4]
    by[re.sub(r"_s\d+$", "", name)].append(row)
    print(f"| {name} | {q1:.2e} | {q4:.2e} | {q4/q1:.2f} | {tq4/tq1:.2f} | {e1:.2f} | {q4/tq4:.2f} |")
print("\n| variant, median | KE q1 | KE q4 | q4/q1 | theory q4/q1 | 0.2-1 s / theory | q4 / theory |\n|---|---|---|---|---|---|---|")
for v, rows in by.items():
    c = [statistics.median(x) for x in zip(*rows)]
    print(f"| {v} ({len(rows)}) | {c[0]:.2e} | {c[1]:.2e} | {c[2]:.2f} | {c[3]:.2f} | {c[4]:.2f} | {c[5]:.2f} |")
