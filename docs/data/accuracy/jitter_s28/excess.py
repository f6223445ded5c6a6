"""The jittered tank's numerical energy: the run's kinetic energy against linear wave theory's for
its own initial surface (cpmflume.validation.SurfaceWaves), as the time at which the run's 0.2 s
running mean first exceeds the theory's by 1.5x, and the ratio of the two over 1-2 s and 2-3 s.
Usage: /usr/bin/python3 excess.py RUN... (the time series every 0.004 s or finer)"""
import os
import sys

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "../../../../python"))
from cpmflume import load_run  # noqa: E402
from cpmflume.validation import SurfaceWaves  # noqa: E402

print("| run | departs (1.5x the theory) | KE / theory, 0.2-1 s | 1-2 s | 2-3 s |")
print("|---|---|---|---|---|")
for d in sys.argv[1:]:
    r = load_run(d)
    waves = SurfaceWaves(r.snapshot(0), r.summary["l0"], 1.0, 0.5)
    t, ke = r.series["t"], r.series["energy.ke"]
    theory = np.array([waves.kinetic_energy(q) for q in t])
    width = max(1, int(round(0.2 / np.median(np.diff(t)))))
    kernel = np.ones(width) / width
    run_mean, theory_mean = np.convolve(ke, kernel, "valid"), np.convolve(theory, kernel, "valid")
    tc = t[width // 2: width // 2 + len(run_mean)]
    late = (tc > 0.3) & (run_mean > 1.5 * theory_mean)
    departs = f"{tc[late][0]:.2f} s" if late.any() else "never"
    ratios = []
    for a, b in ((0.2, 1.0), (1.0, 2.0), (2.0, 3.0)):
        m = (t >= a) & (t <= b)
        ratios.append(ke[m].mean() / waves.mean_kinetic_energy(a, b) if m.any() else float("nan"))
    print(f"| {os.path.basename(d.rstrip('/'))} | {departs} | " + " | ".join(f"{x:.2f}" for x in ratios) + " |")
