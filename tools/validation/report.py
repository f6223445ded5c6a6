"""Numbers and figures of docs/validation.md from the runs of run_validation.sh."""
import os
import sys

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "..", "python"))
from cpmflume import load_run  # noqa: E402
from cpmflume import plots  # noqa: E402
from cpmflume.validation import (column_height, dam_break_front, hydrostatic_error, period_from_energy,  # noqa: E402
                                 sloshing_period, sloshing_theory)

out, fig = sys.argv[1], sys.argv[2]
os.makedirs(fig, exist_ok=True)
R = lambda name: load_run(os.path.join(out, name))  # noqa: E731


def cost(r):
    s = r.summary
    return (f"{s['particles']['fluid']} fluid + {s['particles']['wall'] + s['particles']['dummy']} solid, {s['steps']} steps, "
            f"{s['wall_time_s']:.0f} s on {s['ranks']} ranks, PPE {s['ppe']['mean_iterations']:.1f} its")


print("\n## Hydrostatic tank (t = 11.3 s = 50 sqrt(H/g))")
for name in ("hydro_l002", "hydro_l002_jitter", "hydro_l001", "hydro_l001_jitter"):
    r = R(name)
    e, e0 = hydrostatic_error(r.snapshot(-1)), hydrostatic_error(r.snapshot(0))
    print(f"| {name} | {100 * e['error_interior']:.3f}% | {100 * e['error_with_walls']:.3f}% | {e['max_speed']:.2e} m/s | "
          f"{(e['surface_level'] - e0['surface_level']) / r.summary['l0']:+.3f} l0 | {r.summary['penetrations']} | "
          f"{r.summary['particles']['fluid_final'] - r.summary['particles']['fluid']} | {cost(r)} |")
    plots.plot_hydrostatic(r.snapshot(-1), os.path.join(fig, f"{name}.png"))
plots.plot_series([R("hydro_l002"), R("hydro_l002_jitter")], ["energy.ke", "pbottom.p"], os.path.join(fig, "hydro_series.png"),
                  labels=["lattice", "jitter 0.1 l0"])

print("\n## Dam break (a = 1 m): lead over Martin & Moyce")
dams = [R(n) for n in ("dam_l004", "dam_l002", "dam_l001")]
for name, r in zip(("l0 = 0.04", "l0 = 0.02", "l0 = 0.01"), dams):
    lead = dam_break_front(r, 1.0)
    col = column_height(r, 1.0)
    print(f"| {name} | " + " | ".join(f"{100 * lead[k]:+.1f}%" for k in sorted(lead)) + " | " +
          " | ".join(f"{100 * col[k]:+.1f}%" for k in sorted(col)) + f" | {r.summary['penetrations']} | {cost(r)} |")
plots.plot_dam_break(dams, 1.0, os.path.join(fig, "dam_break_front.png"), labels=["l0 = 0.04", "l0 = 0.02", "l0 = 0.01"])
fine = dams[-1]
files = fine.snapshot_files()
for k, idx in enumerate((len(files) // 3, 2 * len(files) // 3, -1)):
    plots.plot_snapshot(fine.snapshot(idx), os.path.join(fig, f"dam_break_snapshot_{k}.png"), field="pressure", xlim=(-0.1, 4.1), ylim=(-0.1, 2.1))

print("\n## Sloshing (L = 1 m, h = 0.5 m, ka = 0.1): the first mode's amplitude (probe mode1), and from the kinetic energy")
theory = sloshing_theory(1.0, 0.5)
w = 2 * np.pi / theory
for name in ("slosh_l002", "slosh_l001"):
    r = R(name)
    m, p = sloshing_period(r, "mode1.amplitude", 0.0), period_from_energy(r)
    dt = r.summary["t_end"] / r.summary["steps"]
    print(f"| {name} | {m['period']:.4f} s | {100 * (m['period'] - theory) / theory:+.2f}% | {100 * m['decay_per_period']:.2f}% | "
          f"{100 * np.pi * w * dt / 2:.2f}% | {p['period']:.4f} s | {100 * p['decay_per_period']:.1f}% | {cost(r)} |")
plots.plot_series([R("slosh_l002"), R("slosh_l001")], ["mode1.amplitude", "energy.ke"], os.path.join(fig, "sloshing.png"), labels=["l0 = 0.02", "l0 = 0.01"])
