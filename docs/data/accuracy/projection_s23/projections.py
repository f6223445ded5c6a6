"""Is the approximate projection the per-step mechanism? The suite's jittered tank and sloshing tank
(docs/data/accuracy/dt_s22/core_cases.py) with the projection repeated within a step
(-cpm_study_projections N: the corrected velocity projected N - 1 more times with the same
stencils, the divergence source alone and homogeneous boundary data). If applying I - G L^-1 D
grew particle-scale noise, the case's step with two projections would behave like half the step
with one. Runs into OUT/<case>_dt<dt>_P<N>, then prints each case's criteria and the mean rms
velocity change of a repeated projection relative to the rms speed.
Usage: source tools/env.sh; PYTHONPATH=python /usr/bin/python3 docs/data/accuracy/projection_s23/projections.py OUT [CASE ...]
(CASE: jitter, slosh; both by default)"""
import os
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "dt_s22"))
from core_cases import CASES, report, run  # noqa: E402

OUT = sys.argv[1]
names = sys.argv[2:] or ["jitter", "slosh"]
for name in names:
    case, dt, sets = CASES[name]
    for step, projections in ((dt, 1), (dt, 2), (dt, 3), (dt / 2, 1), (dt / 2, 2)):
        d = os.path.join(OUT, f"{name}_dt{step:g}_P{projections}")
        r = run(case, sets | {"time.dt": step}, d, 1, ["-cpm_study_projections", str(projections)])
        report(os.path.basename(d).replace(f"dt{step:g}", "dt" if step == dt else "half"), r)
        print(f"{'':28s} repeated projection: rms velocity change / rms speed {r.summary.get('study_reprojection_change', 0):.4g} per step", flush=True)
