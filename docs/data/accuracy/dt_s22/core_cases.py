"""The core validation cases (docs/validation.md) at the case's step, at half of it per step, and at
half of it with numerics.regularisation_dt = the case's step (the regularisations and the
collisions per second). Runs into OUT/<case>_<variant>, then prints each case's criteria.
Usage: source tools/env.sh; /usr/bin/python3 docs/data/accuracy/dt_s22/core_cases.py OUT [RANKS [KEY=VALUE ...]]
(the KEY=VALUE pairs are -set overrides added to every run, e.g. numerics.collision.distance_ratio=0.7)"""
import math
import os
import subprocess
import sys

import numpy as np

from cpmflume import load_run
from cpmflume.validation import dam_break_front, hydrostatic_error, period_from_energy, sloshing_theory

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))))
EXE = os.path.join(ROOT, "build", "cpm_petsc")
H, G = 0.5, 9.81
CASES = {  # the test suite's short versions (tests/e2e/test_hydrostatic.py, test_dam_break.py, test_sloshing.py)
    "jitter": ("hydrostatic", 4e-3, {"resolution.l0": 0.02, "resolution.jitter": 0.1, "time.end": 50 * math.sqrt(H / G),
                                     "output.snapshot_interval": 0.25, "output.timeseries_interval": 0.05}),
    "dam": ("dam_break", 2e-3, {"resolution.l0": 0.04, "time.end": 2.6 / math.sqrt(2 * G), "output.snapshot_interval": 0}),
    "slosh": ("sloshing", 4e-3, {"resolution.l0": 0.01, "time.end": 3.6, "output.snapshot_interval": 0, "output.timeseries_interval": 0.005}),
}


def run(case, sets, out, ranks=1, options=()):
    """Runs cases/<case>.yaml with the -set overrides `sets` and the PETSc `options` into out, unless done."""
    if os.path.exists(os.path.join(out, "summary.json")):
        return load_run(out)
    cmd = ["mpirun", "-n", str(ranks), EXE, "-case", os.path.join(ROOT, "cases", case + ".yaml"), "-out", out, "-set", "output.monitor_every=0"]
    for k, v in sets.items():
        cmd += ["-set", f"{k}={v}"]
    cmd += list(options)
    os.makedirs(out, exist_ok=True)
    with open(os.path.join(out, "stdout.log"), "w") as log:
        subprocess.run(cmd, check=True, stdin=subprocess.DEVNULL, stdout=log, stderr=subprocess.STDOUT)
    return load_run(out)


def report(name, r):
    s = r.summary
    head = f"{name:28s} {s['status']:9s} steps {s['steps']:6d} pen {s['penetrations']} removed {s['removed_particles']} pairs/step {s['collisions']['fluid_pairs'] / s['steps']:5.1f} solid/step {s['collisions']['fluid_solid'] / s['steps']:5.2f}"
    if name.startswith("jitter"):
        snaps = [hydrostatic_error(r.snapshot(i)) for i in range(len(r.snapshot_files()))]
        late = snaps[len(snaps) // 2:]
        fluid = sorted(e["error_interior"] for e in late)
        ke = r.series["energy.ke"]
        print(head, f"| p error median {fluid[len(fluid) // 2]:.4f} p90 {fluid[int(0.9 * len(fluid))]:.4f} max {fluid[-1]:.4f}"
              f" max|v| end {snaps[-1]['max_speed']:.4f} KE 2nd/1st half {ke[len(ke) // 2:].max() / max(ke[:len(ke) // 2].max(), 1e-12):.2f}"
              f" level drift {abs(snaps[-1]['surface_level'] - snaps[0]['surface_level']) / 0.02:.3f} l0")
    elif name.startswith("dam"):
        lead = dam_break_front(r, 1.0)
        print(head, "| lead " + " ".join(f"{k[5:]} {v:+.3f}" for k, v in lead.items()))
    else:
        p = period_from_energy(r)
        th = sloshing_theory(1.0, 0.5)
        t, ke = r.series["t"], r.series["energy.ke"]
        print(head, f"| period {p['period']:.4f} s ({(p['period'] - th) / th:+.2%}) decay/period {p['decay_per_period']:+.4f}"
              f" noise floor {ke[t > 2.5].min():.4f} J/m")


if __name__ == "__main__":
    OUT, RANKS = sys.argv[1], int(sys.argv[2]) if len(sys.argv) > 2 else 1
    EXTRA = dict(a.split("=", 1) for a in sys.argv[3:])
    for name, (case, dt, sets) in CASES.items():
        for tag, extra in (("dt", {"time.dt": dt}), ("half", {"time.dt": dt / 2}), ("half_per_second", {"time.dt": dt / 2, "numerics.regularisation_dt": dt})):
            suffix = "".join(f"_{k.split('.')[-1]}{v}" for k, v in EXTRA.items())  # so that other overrides never reuse a run
            d = os.path.join(OUT, f"{name}_{tag}_np{RANKS}{suffix}")
            report(os.path.basename(d), run(case, sets | extra | EXTRA, d, RANKS))
