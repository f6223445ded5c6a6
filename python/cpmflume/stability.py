"""Stability verdicts for runs at the extremes of the method's parameters (docs/stability.md).

A run is *stable* when it completed (no NaN, no KSP failure, no collapsing dt), no particle went
through a wall, every fluid particle is accounted for (final + removed = initial), and its kinetic
energy stayed below the energy the flow could have: the potential energy of the fluid above the
lowest wall point plus twice the incident wave's kinetic energy (a solitary wave carries equal
kinetic and potential energy). A blow-up breaks that bound by orders of magnitude.
"""
from __future__ import annotations

from typing import Dict, List, Optional

import numpy as np

from .run import Run, load_run, wall_time

G = 9.81


def energy_bound(run: Run) -> Optional[float]:
    """Available energy per unit width [J/m] from the first snapshot, or None without one."""
    files = run.snapshot_files()
    if not files:
        return None
    s = run.snapshot(0)
    if s.kind is None:
        return None
    rho = float(run.case.get("fluid", {}).get("density", 1000.0))
    g = abs(float(run.case.get("fluid", {}).get("gravity", [0, -G])[1]))
    l0 = float(run.summary["l0"])
    fluid = s.kind == 0
    y_low = float(np.min(s.position[~fluid, 1])) if np.any(~fluid) else float(np.min(s.position[:, 1]))
    pe = rho * l0 * l0 * g * float(np.sum(s.position[fluid, 1] - y_low))
    return pe + 2.0 * float(run.summary.get("wave", {}).get("bulge_ke", 0.0))


def verdict(path: str) -> Dict[str, object]:
    """The stability checks of one run directory."""
    run = load_run(path)
    s = run.summary
    p = s.get("particles", {})
    lost = p.get("fluid", 0) - p.get("fluid_final", 0) - s.get("removed_particles", 0)
    row: Dict[str, object] = {"case": s.get("case"), "status": s.get("status"), "steps": s.get("steps"), "t_end": s.get("t_end"),
                              "l0": s.get("l0"), "penetrations": s.get("penetrations"), "removed": s.get("removed_particles"),
                              "lost": lost, "cfl_breaches": s.get("cfl_breaches"), "wall_pushes": s.get("wall_pushes"),
                              "velocity_jumps": (s.get("velocity_jumps") or {}).get("count"),
                              "wall_s": wall_time(s)}
    ke_cols = [c for c in run.series if c.endswith(".ke") and not c.startswith("overtopping")]
    ke_max = max((float(np.max(run.series[c])) for c in ke_cols), default=None)
    bound = energy_bound(run)
    row["ke_max"] = ke_max
    row["energy_bound"] = bound
    # volume: the particles' own measure, their number density inside the fluid at the end (the
    # particle count is conserved by construction and checked as "lost" above)
    files = run.snapshot_files()
    if files:
        last = run.snapshot(-1)
        if last.density is not None and last.kind is not None and last.free_surface is not None:
            inner = (last.kind == 0) & (last.free_surface == 0)
            rho = float(run.case.get("fluid", {}).get("density", 1000.0))
            row["density_error"] = float(np.mean(last.density[inner]) / rho - 1.0) if np.any(inner) else None
    bounded = ke_max is None or bound is None or ke_max <= bound
    row["stable"] = bool(s.get("status") == "completed" and s.get("penetrations", 0) == 0 and lost == 0 and bounded)
    if s.get("status") != "completed":
        row["cause"] = s.get("failure", "")[:160]
    elif not bounded:
        row["cause"] = "kinetic energy %.3g J/m above the available %.3g J/m" % (ke_max, bound)
    return row


def verdicts(paths: List[str]) -> List[Dict[str, object]]:
    return [verdict(p) for p in paths]
