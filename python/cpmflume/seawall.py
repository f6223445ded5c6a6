"""The seawall benchmark's outputs (flume.md): headline numbers, time-series plots on the lab
clock, and particle snapshots at the characteristic moments, for one run or several overlaid."""
from __future__ import annotations

import os
from typing import Dict, List, Optional, Sequence

import numpy as np

from .run import Run, wall_time

GAUGES = ("g1", "g3", "g22", "g28", "g37", "g38", "g39", "g40")
SENSORS = ("p1", "p3", "p6", "p7", "p11", "p12")


def lab_time(run: Run) -> np.ndarray:
    """t_lab (t = 0 when the crest passes g1, flume.md) if the run has it, else t."""
    return run.series["t_lab"] if "t_lab" in run.series else run.series["t"]


#: The default averaging window of the windowed peaks [s]. An impact's impulsive spike is not
#: reproducible at l0 = 0.02 (four runs that differ only in rank count: p7's peak spread 17%
#: of its mean), its quasi-static part is (50 ms window: 3%); docs/accuracy-vs-cost.md.
PEAK_WINDOW = 0.05


def windowed_peak(t: np.ndarray, x: np.ndarray, window: float) -> float:
    """The largest value, over the sample times, of x averaged over a centred window of `window`
    seconds.

    The average is exact for the piecewise-linear signal through the samples, which may be
    unevenly spaced (adaptive dt); near the ends the window is cut to the record, and a window
    longer than the record gives the record's mean. So the result depends on the sampling
    (`output.timeseries_interval`) only as far as the samples miss the signal. window <= 0: the
    plain peak. NaN samples give NaN.
    """
    t = np.asarray(t, dtype=float)
    x = np.asarray(x, dtype=float)
    if window <= 0 or len(t) < 2:
        return float(np.max(x))
    dt = np.diff(t)
    slope = np.diff(x) / np.where(dt > 0, dt, 1.0)
    cum = np.concatenate(([0.0], np.cumsum(0.5 * (x[1:] + x[:-1]) * dt)))

    def integral(tau: np.ndarray) -> np.ndarray:
        # the integral from t[0] to tau of the linear interpolant: quadratic within a sample interval
        k = np.clip(np.searchsorted(t, tau, side="right") - 1, 0, len(t) - 2)
        s = tau - t[k]
        return cum[k] + x[k] * s + 0.5 * slope[k] * s * s

    lo = np.maximum(t - 0.5 * window, t[0])
    hi = np.minimum(t + 0.5 * window, t[-1])
    span = hi - lo
    mean = (integral(hi) - integral(lo)) / np.where(span > 0, span, 1.0)
    return float(np.max(np.where(span > 0, mean, x)))


def headline(run: Run, window: float = PEAK_WINDOW) -> Dict[str, float]:
    """The numbers an engineer asks for first: overtopping volume, KE and their ratios to the
    bulge, peak dynamic pressures and forces (the plain peak, and the peak of the `window`-second
    average, which is the reproducible part), the crest at g1, and the cost."""
    res = run.summary.get("results", {})
    s = run.series
    tag = f"{window * 1000:g}ms".replace(".", "p")  # keys use dots as separators
    out: Dict[str, float] = {}
    for key in ("overtopping.volume", "overtopping.volume_ratio", "overtopping.ke", "overtopping.ke_ratio", "overtopping.ke_density"):
        if key in res:
            out[key] = res[key]
    for p in SENSORS:
        if f"{p}.pdyn_max" in res:
            out[f"{p}.pdyn_max"] = res[f"{p}.pdyn_max"]
        if window > 0 and f"{p}.pdyn" in s:
            out[f"{p}.pdyn_max_{tag}"] = windowed_peak(s["t"], s[f"{p}.pdyn"], window)
    for f in ("seaward", "lee"):
        for q in ("FH", "FV"):
            for ext in ("max", "min"):
                k = f"{f}.{q}_{ext}"
                if k in res:
                    out[k] = res[k]
            if window > 0 and f"{f}.{q}" in s:
                out[f"{f}.{q}_max_{tag}"] = windowed_peak(s["t"], s[f"{f}.{q}"], window)
                out[f"{f}.{q}_min_{tag}"] = -windowed_peak(s["t"], -s[f"{f}.{q}"], window)
    if "g1.eta" in s:
        out["g1.eta_max"] = float(np.max(s["g1.eta"]))
    out["wall_time_s"] = wall_time(run.summary, float("nan"))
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


def snapshot_times(run: Run) -> np.ndarray:
    """Simulation time of every snapshot, in file order (NaN where a file has none)."""
    import h5py

    times = []
    for f in run.snapshot_files():
        with h5py.File(f, "r") as h:
            times.append(float(h.attrs.get("time", np.nan)))
    return np.asarray(times)


def nearest_snapshot(run: Run, t: float) -> int:
    """Index of the snapshot closest to simulation time t."""
    return int(np.nanargmin(np.abs(snapshot_times(run) - t)))


#: The snapshots' view of the seawall: x and y limits [m].
WINDOW = ((10.2, 11.4), (0.1, 0.5))


def window_clim(snaps, xlim=WINDOW[0], ylim=WINDOW[1]):
    """Pressure colour range of the fluid in view, 0 to its 99.5th percentile (the whole flume's
    range is set by the deep water near the paddle, which left the seawall in one colour)."""
    vals = []
    for s in snaps:
        pos = s.position
        inside = (s.kind == 0) & (pos[:, 0] >= xlim[0]) & (pos[:, 0] <= xlim[1]) & (pos[:, 1] >= ylim[0]) & (pos[:, 1] <= ylim[1])
        vals.append(np.asarray(s.field("pressure"))[inside])
    v = np.concatenate(vals) if vals else np.array([])
    return (0.0, float(np.percentile(v, 99.5))) if len(v) else None


def plot_sequence(run: Run, t0: float, t1: float, out: str, frames: int = 8,
                  xlim=WINDOW[0], ylim=WINDOW[1]) -> Optional[str]:
    """Particles coloured by pressure at `frames` snapshots spread evenly over [t0, t1] (the
    nearest to each time, each used once), on one colour scale, two columns. None when the run
    has fewer than four distinct snapshots in that interval."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from .plots import _dot_size, _visible

    times = snapshot_times(run)
    picks = []
    for t in np.linspace(t0, t1, frames):
        i = int(np.nanargmin(np.abs(times - t)))
        if t0 - 0.5 * (t1 - t0) / frames <= times[i] <= t1 + 0.5 * (t1 - t0) / frames and i not in picks:
            picks.append(i)
    if len(picks) < 4:
        return None
    snaps = [run.snapshot(i) for i in picks]

    vmin, vmax = window_clim(snaps, xlim, ylim) or (None, None)
    rows = (len(snaps) + 1) // 2
    aspect = (ylim[1] - ylim[0]) / (xlim[1] - xlim[0])
    fig, axes = plt.subplots(rows, 2, figsize=(11, rows * 5.0 * aspect + 0.9), squeeze=False, sharex=True, sharey=True,
                             layout="constrained")
    sc = None
    for ax, s in zip(axes.flat, snaps):
        pos, fluid = s.position, s.kind == 0
        size = _dot_size(_visible(pos, xlim, ylim)) * 0.5  # half-width panels
        ax.scatter(pos[~fluid, 0], pos[~fluid, 1], s=size, c="0.6", linewidths=0)
        sc = ax.scatter(pos[fluid, 0], pos[fluid, 1], s=size, c=np.asarray(s.field("pressure"))[fluid], cmap="viridis",
                        vmin=vmin, vmax=vmax, linewidths=0)
        ax.set_xlim(*xlim)
        ax.set_ylim(*ylim)
        ax.set_aspect("equal")
        ax.set_title("t = %.2f s (t_lab = %.2f s)" % (s.time, s.time - run_t0(run)), fontsize="small")
    for ax in list(axes.flat)[len(snaps):]:
        ax.set_visible(False)
    if sc is not None:
        fig.colorbar(sc, ax=axes.ravel().tolist(), shrink=0.6, label="pressure [Pa]")
    fig.savefig(out, dpi=110)
    plt.close(fig)
    return out


def run_t0(run: Run) -> float:
    """t - t_lab: the simulation time at which the theoretical crest passes g1 (0 if unknown)."""
    s = run.series
    if "t_lab" in s and len(s["t"]):
        return float(s["t"][0] - s["t_lab"][0])
    return 0.0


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
        m = moments(run)
        for name, t in m.items():
            i = nearest_snapshot(run, t)
            snap = run.snapshot(i)
            path = os.path.join(outdir, f"snapshot_{name}.png")
            plot_snapshot(snap, path, field="pressure", xlim=WINDOW[0], ylim=WINDOW[1],
                          title=f"{name}: t = {snap.time:.2f} s, pressure [Pa]", clim=window_clim([snap]))
            written.append(path)
        if "breaker" in m:
            # from before the breaker to 0.25 s after the lee-side jet (or the impact)
            t1 = max(m.get("lee_jet", m["impact"]), m["impact"]) + 0.25
            path = plot_sequence(run, m["breaker"] - 0.25, t1, os.path.join(outdir, "snapshot_sequence.png"))
            if path:
                written.append(path)
    return written
