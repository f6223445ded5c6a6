"""The jittered tank at half its step, per second, without and with -cpm_study_divergence_per_second
everywhere, over jitter seeds 2-4 (the suite's is 1), and on 2 ranks with seed 1: how much of the
option's gain is the option's and how much one noisy run's. Also the case's step with 1 and 2
projections and half the step on 2 ranks (the first finding at another rank count).
Usage: source tools/env.sh; PYTHONPATH=python /usr/bin/python3 docs/data/accuracy/projection_s23/seeds.py OUT"""
import os
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "dt_s22"))
from core_cases import CASES, report, run  # noqa: E402

OUT = sys.argv[1]
case, dt, sets = CASES["jitter"]
DIV = ["-cpm_study_divergence_per_second", "everywhere"]
runs = [(f"jitter_half_per_second{d}_seed{k}", 1, dt / 2, {"numerics.regularisation_dt": dt, "resolution.seed": k}, o)
        for k in (2, 3, 4) for d, o in (("", []), ("_div", DIV))]
runs += [(f"jitter_half_per_second{d}_np2", 2, dt / 2, {"numerics.regularisation_dt": dt}, o) for d, o in (("", []), ("_div", DIV))]
runs += [("jitter_dt_P1_np2", 2, dt, {}, []), ("jitter_dt_P2_np2", 2, dt, {}, ["-cpm_study_projections", "2"]), ("jitter_half_P1_np2", 2, dt / 2, {}, [])]
for name, ranks, step, extra, opts in runs:
    report(name, run(case, sets | {"time.dt": step} | extra, os.path.join(OUT, name), ranks, opts))
