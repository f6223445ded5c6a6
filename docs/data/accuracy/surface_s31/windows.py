"""KE over time windows against linear wave theory of each run's own initial surface (seeds 1 and 3), for
run.sh's output directory jit/ in the working directory (results.txt). Usage: /usr/bin/python3 windows.py"""
import sys; import os; sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), '../../../../python'))
from cpmflume import load_run
from cpmflume.validation import SurfaceWaves
wins = [(0.0, 0.1), (0.1, 0.2), (0.2, 0.4), (0.4, 0.7), (0.7, 1.0), (1, 2), (2, 3)]
print("| run | " + " | ".join(f"{a}-{b} s" for a, b in wins) + " |")
for s in [1, 3]:
    for v in ['method', 'r05', 'r1']:
        r = load_run(f'jit/{v}_s{s}')
        t, ke = r.series['t'], r.series['energy.ke']
        w = SurfaceWaves(r.snapshot(0), 0.02, 1.0, 0.5)
        row = []
        for a, b in wins:
            m = (t >= a) & (t <= b)
            row.append(f"{ke[m].mean() / w.mean_kinetic_energy(max(a, 1e-3), b):.2f}")
        print(f"| {v}_s{s} | " + " | ".join(row) + " |")
