"""Which mechanism makes the jittered tank noisier at half the step, with every regularisation per
second: the suite's jittered tank (l0 = 0.02, +-0.1 l0, 50 sqrt(H/g)) at dt 4e-3 and 2e-3, both with
numerics.regularisation_dt = 4e-3, with one mechanism changed at a time.
Usage: source tools/env.sh; /usr/bin/python3 docs/data/accuracy/dt_s22/jitter_variants.py OUT [VARIANT ...]
(VARIANT: base, noclamp, divergence, noshift, elastic, fixed; all of them by default)"""
import math
import os
import subprocess
import sys

from cpmflume import load_run
from cpmflume.validation import hydrostatic_error

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))))
EXE = os.path.join(ROOT, "build", "cpm_petsc")
OUT = sys.argv[1]
BASE = {"resolution.l0": 0.02, "resolution.jitter": 0.1, "time.end": 50 * math.sqrt(0.5 / 9.81), "output.snapshot_interval": 0.25,
        "output.timeseries_interval": 0.05, "numerics.regularisation_dt": 4e-3}
VARIANTS = {
    "base": {},
    "noclamp": {"numerics.clamp_negative_pressure": "false"},
    "divergence": {"numerics.source": "divergence"},
    "noshift": {"numerics.shifting.enabled": "false"},
    "elastic": {"numerics.collision.restitution": 1.0},
    "fixed": {"time.mode": "fixed"},
}
names = sys.argv[2:] or list(VARIANTS)
if set(names) - set(VARIANTS):
    sys.exit(f"unknown variant(s) {sorted(set(names) - set(VARIANTS))}; known: {', '.join(VARIANTS)}")
for name in names:
    for dt in (4e-3, 2e-3):
        out = os.path.join(OUT, f"{name}_dt{dt:g}")
        if not os.path.exists(os.path.join(out, "summary.json")):
            cmd = ["mpirun", "-n", "1", EXE, "-case", os.path.join(ROOT, "cases", "hydrostatic.yaml"), "-out", out, "-set", "output.monitor_every=0"]
            for k, v in (BASE | VARIANTS[name] | {"time.dt": dt}).items():
                cmd += ["-set", f"{k}={v}"]
            os.makedirs(out, exist_ok=True)
            with open(os.path.join(out, "stdout.log"), "w") as log:
                failed = subprocess.run(cmd, stdin=subprocess.DEVNULL, stdout=log, stderr=subprocess.STDOUT).returncode
            if failed:
                print(f"{name:12s} dt {dt:g}: failed (see {out}/stdout.log)", flush=True)
                continue
        r = load_run(out)
        snaps = [hydrostatic_error(r.snapshot(i)) for i in range(len(r.snapshot_files()))]
        fluid = sorted(e["error_interior"] for e in snaps[len(snaps) // 2:])
        ke = r.series["energy.ke"]
        late = ke[len(ke) // 2:]
        print(f"{name:12s} dt {dt:g}: {r.summary['status']:9s} p error median {fluid[len(fluid) // 2]:.4f} p90 {fluid[int(0.9 * len(fluid))]:.4f}"
              f" | KE 2nd half mean {late.mean():.3e} J/m | max|v| end {snaps[-1]['max_speed']:.3f}"
              f" | pairs/step {r.summary['collisions']['fluid_pairs'] / r.summary['steps']:.1f}", flush=True)
