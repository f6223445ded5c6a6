"""The suite's jittered tank, dam break or sloshing tank (docs/data/accuracy/dt_s22/core_cases.py) at
half the case's step with numerics.regularisation_dt = the case's step, without and with
-cpm_study_divergence_per_second MODE, and at a quarter of the step with it. Runs into OUT/<case>_<tag>.
Usage: source tools/env.sh; PYTHONPATH=python /usr/bin/python3 docs/data/accuracy/projection_s23/divergence_per_second.py OUT CASE [MODE]
(CASE: jitter, dam, slosh; MODE: everywhere (the default), interior)"""
import os
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "dt_s22"))
from core_cases import CASES, report, run  # noqa: E402

OUT, name = sys.argv[1], sys.argv[2]
mode = sys.argv[3] if len(sys.argv) > 3 else "everywhere"
suffix = "" if mode == "everywhere" else "_" + mode
case, dt, sets = CASES[name]
for tag, step, opts in (("half_per_second", dt / 2, []), ("half_per_second_div" + suffix, dt / 2, ["-cpm_study_divergence_per_second", mode]),
                        ("quarter_per_second_div" + suffix, dt / 4, ["-cpm_study_divergence_per_second", mode])):
    d = os.path.join(OUT, f"{name}_{tag}")
    report(f"{name}_{tag}", run(case, sets | {"time.dt": step, "numerics.regularisation_dt": dt}, d, 1, opts))
