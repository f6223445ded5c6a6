"""The jittered tank's surface as linear water waves (docs/validation.md section 2): the energy
and the surface speeds that linear theory gives for a run's own initial surface (fluid at rest,
the top row's heights perturbed by the jitter), against the run's, at a few instants.
Usage: /usr/bin/python3 linear.py RUN... (runs with snapshots every 0.02 s and the time series
every 0.004 s, as in README.md)."""
import os
import sys

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "../../../../python"))
from cpmflume import load_run  # noqa: E402
from cpmflume.validation import SurfaceWaves  # noqa: E402

T_RUN = 50 * np.sqrt(0.5 / 9.81)
for d in sys.argv[1:]:
    r = load_run(d)
    l0 = r.summary["l0"]
    waves = SurfaceWaves(r.snapshot(0), l0, 1.0, 0.5)
    t, ke = r.series["t"], r.series["energy.ke"]
    window = (t >= 0.2) & (t <= 1.0)
    print(f"== {os.path.basename(d.rstrip('/'))}: l0 = {l0}, surface potential energy {waves.potential_energy:.2e} J/m; "
          f"KE over 0.2-1 s: theory {waves.mean_kinetic_energy(0.2, 1.0):.3e}, run {ke[window].mean():.3e} J/m")
    for t0 in (1.0, 5.65, T_RUN - 0.5):
        ts = np.linspace(t0, t0 + 0.5, 200)
        peak = max(waves.surface_speeds(q).max() for q in ts)
        row = max(waves.surface_speeds(q, layer=l0).max() for q in ts)
        print(f"   theory over {t0:.2f}-{t0 + 0.5:.2f} s: largest speed at the surface {peak:.3f} m/s, over the top row {row:.3f} m/s, "
              f"KE {waves.mean_kinetic_energy(t0, t0 + 0.5):.2e} J/m")
    rms = np.mean([np.sqrt(np.mean(waves.surface_speeds(q, layer=l0) ** 2)) for q in np.linspace(0.2, 1.0, 50)])
    print(f"   theory: the top row's rms speed over 0.2-1 s {rms:.4f} m/s")
    print("| t (s) | KE theory (J/m) | KE run, +-0.05 s | largest speed, theory: surface / top row | largest fluid speed, run | rms speed, theory's top row / run's surface particles |")
    print("|---|---|---|---|---|---|")
    for snap in (r.snapshot(i) for i in range(1, len(r.snapshot_files()))):
        ts = float(snap.time)
        if not any(abs(ts - q) < 1e-6 for q in (0.1, 0.2, 0.3, 0.5, 1.0, 1.5, 2.0, 2.5, 3.0)):
            continue
        m = (t > ts - 0.05) & (t < ts + 0.05)
        fl = snap.kind == 0
        surf = fl & (snap.free_surface > 0)
        speed = np.hypot(snap.velocity[:, 0], snap.velocity[:, 1])
        theory, top = waves.surface_speeds(ts), waves.surface_speeds(ts, layer=l0)
        print(f"| {ts:.2f} | {waves.mean_kinetic_energy(ts - 0.05, ts + 0.05):.2e} | {ke[m].mean():.2e} | {theory.max():.3f} / {top.max():.3f} | "
              f"{speed[fl].max():.3f} | {np.sqrt(np.mean(top ** 2)):.3f} / {np.sqrt(np.mean(speed[surf] ** 2)):.3f} |")
