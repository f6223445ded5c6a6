"""The seawall benchmark's outputs (flume.md): headline numbers, time-series plots on the lab
clock, and particle snapshots at the characteristic moments, for one run or several overlaid."""
from __future__ import annotations

import os
from typing import Dict, List, Optional, Sequence

import numpy as np

from .run import Run

GAUGES = ("g1", "g3", "g22", "g28", "g37", "g38", "g39", "g40")
SENSORS = ("p1", "p3", "p6", "p7", "p11", "p12")


def lab_time(run: Run) -> np.ndarray:
    """t_lab (t = 0 when the crest passes g1, flume.md) if the run has it, else t."""
    return run.series["t_lab"] if "t_lab" in run.series else run.series["t"]


def headline(run: Run) -> Dict[str, float]:
    """The numbers an engineer asks for first: overtopping volume, KE and their ratios to the
    bulge, peak dynamic pressures and forces, the crest at g1, and the cost."""
    res = run.summary.get("results", {})
    s = run.series
    out: Dict[str, float] = {}
    for key in ("overtopping.volume", "overtopping.volume_ratio", "overtopping.ke", "overtopping.ke_ratio", "overtopping.ke_density"):
        if key in res:
            out[key] = res[key]
    for p in SENSORS:
        if f"{p}.pdyn_max" in res:
            out[f"{p}.pdyn_max"] = res[f"{p}.pdyn_max"]
    for f in ("seaward", "lee"):
        for q in ("FH", "FV"):
            for ext in ("max", "min"):
                k = f"{f}.{q}_{ext}"
                if k in res:
                    out[k] = res[k]
    if "g1.eta" in s:
        out["g1.eta_max"] = float(np.max(s["g1.eta"]))
    out["wall_time_s"] = run.summary.get("wall_time_s", float("nan"))
    out["steps"] = run.summary.get("steps", 0)
    out["particles"] = sum(run.summary.get("particles", {}).get(k, 0) for k in ("fluid", "wall", "dummy"))
    return out


def moments(run: Run) -> Dict[str, float]:
    """Simulation times of the paper's characteristic moments, found in the time series: the
    impact (peak landward force on the seaward face), the plunging breaker just before it, and
    the lee-side jet (peak overtopping discharge)."""
    s = run.series
    t = s["t"]
    m: Dict[str, float] = {}
    if "seaward.FH" in s:
        ti = float(t[int(np.argmax(s["seaward.FH"]))])
        m["breaker"] = ti - 0.25
        m["impact"] = ti
    if "overtopping.discharge" in s and np.max(s["overtopping.discharge"]) > 0:
        m["lee_jet"] = float(t[int(np.argmax(s["overtopping.discharge"]))])
    return m


def nearest_snapshot(run: Run, t: float) -> int:
    """Index of the snapshot closest to simulation time t."""
    import h5py

    times = []
    for f in run.snapshot_files():
        with h5py.File(f, "r") as h:
            times.append(float(h.attrs.get("time", np.nan)))
    return int(np.nanargmin(np.abs(np.asarray(times) - t)))


def plot_seawall(runs: Sequence[Run], outdir: str, labels: Optional[Sequence[str]] = None,
                 snapshots: bool = True) -> List[str]:
    """Gauges, dynamic pressures, forces and overtopping on the lab clock (one figure each), and
    pressure snapshots near the seawall at the characteristic moments of the first run."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from .plots import plot_snapshot, run_labels

    os.makedirs(outdir, exist_ok=True)
    names = run_labels(runs, labels)
    written: List[str] = []

    def panel(columns: Sequence[str], fname: str, ylabel: str) -> None:
        cols = [c for c in columns if any(c in r.series for r in runs)]
        if not cols:
            return
        fig, axes = plt.subplots(len(cols), 1, sharex=True, squeeze=False, figsize=(7.5, 1.7 * len(cols) + 0.8))
        for ax, c in zip(axes[:, 0], cols):
            for r, n in zip(runs, names):
                if c in r.series:
                    ax.plot(lab_time(r), r.series[c], lw=1.0, label=n)
            ax.set_ylabel(f"{c}\n{ylabel}", fontsize="small")
            ax.grid(alpha=0.3)
        axes[0, 0].legend(fontsize="x-small", loc="upper left")
        axes[-1, 0].set_xlabel("t_lab [s] (0: crest at g1)")
        axes[-1, 0].set_xlim(-2, 12)
        fig.tight_layout()
        path = os.path.join(outdir, fname)
        fig.savefig(path, dpi=110)
        plt.close(fig)
        written.append(path)

    panel([f"{g}.eta" for g in GAUGES], "gauges.png", "eta [m]")
    panel([f"{p}.pdyn" for p in SENSORS], "pressures.png", "p - p(0) [Pa]")
    panel(["seaward.FH", "seaward.FV", "lee.FH", "lee.FV"], "forces.png", "[N/m]")
    panel(["overtopping.volume", "overtopping.discharge", "overtopping.ke"], "overtopping.png", "")
    if snapshots and runs[0].snapshot_files():
        run = runs[0]
        for name, t in moments(run).items():
            i = nearest_snapshot(run, t)
            snap = run.snapshot(i)
            path = os.path.join(outdir, f"snapshot_{name}.png")
            plot_snapshot(snap, path, field="pressure", xlim=(10.2, 11.4), ylim=(0.1, 0.5),
                          title=f"{name}: t = {snap.time:.2f} s, pressure [Pa]")
            written.append(path)
    return written
