"""The PPE's fluid rows blended between the CPM Laplacian and the exact projection's D G
(-cpm_study_exact_projection c: (1 - c) L + c D G; c = 0 is the method). The suite's short
jittered tank, sloshing tank and dam break (docs/data/accuracy/dt_s22/core_cases.py), 1 rank unless
a run says np2. Runs into OUT/<case>_c<c>[_half][_np2], then prints each case's criteria and, for
the tank, the mean kinetic energy of the first and last quarters of the run.
Usage: source tools/env.sh; PYTHONPATH=python /usr/bin/python3 docs/data/accuracy/exact_projection_s26/blend.py OUT CASE:C[:half][:np2][:seedK] ...
(half: half the case's step; np2: 2 ranks; seedK: jitter seed K, the suite's is 1)"""
import os
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "dt_s22"))
from core_cases import CASES, report, run  # noqa: E402

OUT = sys.argv[1]
for spec in sys.argv[2:]:
    name, c, *flags = spec.split(":")
    case, dt, sets = CASES[name]
    ranks = 2 if "np2" in flags else 1
    step = dt / 2 if "half" in flags else dt
    seeds = {"resolution.seed": int(f[4:]) for f in flags if f.startswith("seed")}
    d = os.path.join(OUT, f"{name}_c{c}" + "".join("_" + f for f in flags))
    r = run(case, sets | {"time.dt": step} | seeds, d, ranks, ["-cpm_study_exact_projection", c])
    report(os.path.basename(d), r)
    ke = r.series["energy.ke"]
    n = len(ke)
    print(f"{'':28s} KE first quarter {ke[: n // 4].mean():.4f} last quarter {ke[-(n // 4):].mean():.4f} J/m; PPE its {r.summary['ppe']['mean_iterations']:.1f};"
          f" wall {r.summary['wall_time_s']:.0f} s", flush=True)
