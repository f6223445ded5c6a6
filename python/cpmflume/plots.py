"""Plots of cpm-petsc runs: time series, dam break against Martin & Moyce, particle snapshots,
hydrostatic pressure profile and snapshot movies.

Every function saves a figure (PNG unless the extension says otherwise) and returns its path.
matplotlib is forced onto the non-interactive Agg backend, so no display is needed.
"""
from __future__ import annotations

import os
import shutil
import subprocess
import sys
import tempfile
from typing import Dict, List, Optional, Sequence, Tuple

import numpy as np

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.colors import BoundaryNorm, ListedColormap  # noqa: E402

from .run import Run, Snapshot, read_snapshot  # noqa: E402
from .validation import MM_COLUMN_H, MM_COLUMN_TAU, MM_FRONT_T, MM_FRONT_Z  # noqa: E402

DPI = 110
G = 9.81

#: Units of the time series columns, by full column name or by quantity (the part after the dot).
_COLUMN_UNITS: Dict[str, str] = {
    "t": "s", "dt": "s", "step": "-", "ppe_iterations": "-", "imbalance": "-",
    "x": "m", "h": "m", "p": "Pa", "ke": "J/m", "volume": "m²",
}
_COLUMN_NAMES: Dict[str, str] = {
    "dt": "time step", "step": "step", "ppe_iterations": "PPE iterations", "imbalance": "slab imbalance (max / mean)",
    "x": "front position", "h": "column height", "p": "pressure", "ke": "kinetic energy",
    "volume": "fluid volume",
}

#: Field name -> (colour bar label, colour map).
SNAPSHOT_FIELDS: Dict[str, Tuple[str, str]] = {
    "pressure": ("pressure p [Pa]", "viridis"),
    "speed": ("speed |u| [m/s]", "plasma"),
    "u": ("horizontal velocity u [m/s]", "RdBu_r"),
    "v": ("vertical velocity v [m/s]", "RdBu_r"),
    "density": ("density rho n/n0 [kg/m^3]", "cividis"),
    "gid": ("particle id", "nipy_spectral"),
    "kind": ("particle kind", "tab10"),
    "free_surface": ("free-surface flag", "coolwarm"),
    "owner_rank": ("owner rank", "tab20"),
}
_KIND_NAMES = ("fluid", "wall", "dummy")


def column_label(name: str) -> str:
    """Axis label with units for a time series column, e.g. ``"pwall.p"`` -> ``"pwall: pressure [Pa]"``.

    Parameters
    ----------
    name : str
        Column name of ``timeseries.csv``.

    Returns
    -------
    str
        A readable label; unknown quantities keep their name and get no unit.
    """
    if "." in name:
        probe, q = name.split(".", 1)
        unit = _COLUMN_UNITS.get(q)
        text = "%s: %s" % (probe, _COLUMN_NAMES.get(q, q))
    else:
        unit = _COLUMN_UNITS.get(name)
        text = _COLUMN_NAMES.get(name, name)
    return "%s [%s]" % (text, unit) if unit else text


def run_labels(runs: Sequence[Run], labels: Optional[Sequence[str]] = None) -> List[str]:
    """Legend labels: the given ones, else the run directory names (full paths if those clash).

    Parameters
    ----------
    runs : sequence of Run
        The runs.
    labels : sequence of str, optional
        Explicit labels, one per run.

    Returns
    -------
    list of str
    """
    if labels is not None:
        if len(labels) != len(runs):
            raise ValueError("%d labels for %d runs" % (len(labels), len(runs)))
        return list(labels)
    names = [os.path.basename(os.path.normpath(r.path)) or r.path for r in runs]
    if len(set(names)) != len(names):
        names = [os.path.normpath(r.path) for r in runs]
    return names


def _save(fig, out: str) -> str:
    d = os.path.dirname(os.path.abspath(out))
    os.makedirs(d, exist_ok=True)
    fig.savefig(out, dpi=DPI, bbox_inches="tight")
    plt.close(fig)
    return out


def plot_series(runs: Sequence[Run], columns: Sequence[str], out: str,
                labels: Optional[Sequence[str]] = None) -> str:
    """Overlay time series of one or several runs, one subplot per column.

    Parameters
    ----------
    runs : sequence of Run
        Runs to overlay.
    columns : sequence of str
        ``timeseries.csv`` columns, e.g. ``["front.x", "energy.ke"]``. A run that lacks a column
        is left out of that subplot; a column that no run has is an error.
    out : str
        Output image path.
    labels : sequence of str, optional
        Legend labels, one per run (default: run directory names).

    Returns
    -------
    str
        ``out``.

    Raises
    ------
    ValueError
        No runs or columns, or a column that none of the runs has.
    """
    runs = list(runs)
    columns = list(columns)
    if not runs or not columns:
        raise ValueError("plot_series needs at least one run and one column")
    missing = [c for c in columns if not any(c in r.series for r in runs)]
    if missing:
        have = sorted(set().union(*(r.series.keys() for r in runs)))
        raise ValueError("column(s) %s not in any run (available: %s)" % (", ".join(missing), ", ".join(have)))
    names = run_labels(runs, labels)
    fig, axes = plt.subplots(len(columns), 1, sharex=True, squeeze=False,
                             figsize=(7.5, 2.6 * len(columns) + 0.6))
    for ax, col in zip(axes[:, 0], columns):
        for run, name in zip(runs, names):
            if col in run.series:
                ax.plot(run.series["t"], run.series[col], lw=1.3, label=name)
        ax.set_ylabel(column_label(col))
        ax.grid(alpha=0.3)
    axes[0, 0].legend(fontsize="small", loc="best")
    axes[-1, 0].set_xlabel("time t [s]")
    fig.tight_layout()
    return _save(fig, out)


def plot_dam_break(runs: Sequence[Run], a: float, out: str, labels: Optional[Sequence[str]] = None,
                   g: float = G, front_probe: str = "front.x", column_probe: str = "column.h") -> str:
    """Dam break against Martin & Moyce (1952).

    Left panel: surge front Z = x_front / a against T = t sqrt(2 g / a). Right panel: residual
    column height H = h / (2 a) against tau = t sqrt(g / a). Martin & Moyce points are markers.

    Parameters
    ----------
    runs : sequence of Run
        Dam-break runs.
    a : float
        Initial column width [m].
    out : str
        Output image path.
    labels : sequence of str, optional
        Legend labels, one per run.
    g : float
        Gravity [m/s²].
    front_probe, column_probe : str
        Time series columns of the front position and the column height. A run without one of
        them is left out of that panel.

    Returns
    -------
    str
        ``out``.
    """
    if a <= 0:
        raise ValueError("a must be > 0, got %r" % a)
    runs = list(runs)
    names = run_labels(runs, labels)
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(11, 4.3))
    for run, name in zip(runs, names):
        t = run.series["t"]
        if front_probe in run.series:
            ax1.plot(t * np.sqrt(2 * g / a), run.series[front_probe] / a, lw=1.4, label=name)
        if column_probe in run.series:
            ax2.plot(t * np.sqrt(g / a), run.series[column_probe] / (2 * a), lw=1.4, label=name)
    ax1.plot(MM_FRONT_T, MM_FRONT_Z, "ko", mfc="none", ms=6, label="Martin & Moyce (1952)")
    ax2.plot(MM_COLUMN_TAU, MM_COLUMN_H, "ks", mfc="none", ms=6, label="Martin & Moyce (1952)")
    ax1.set_xlabel(r"$T = t\,\sqrt{2g/a}$ [-]")
    ax1.set_ylabel(r"$Z = x_\mathrm{front}/a$ [-]")
    ax1.set_title("surge front (a = %g m)" % a)
    ax2.set_xlabel(r"$\tau = t\,\sqrt{g/a}$ [-]")
    ax2.set_ylabel(r"$H = h/(2a)$ [-]")
    ax2.set_title("residual column height")
    for ax in (ax1, ax2):
        ax.grid(alpha=0.3)
        ax.legend(fontsize="small", loc="best")
    fig.tight_layout()
    return _save(fig, out)


def snapshot_field(snap: Snapshot, field: str) -> np.ndarray:
    """Per-particle values of a colourable field.

    Parameters
    ----------
    snap : Snapshot
    field : str
        One of ``SNAPSHOT_FIELDS``.

    Returns
    -------
    numpy.ndarray
        One value per particle.
    """
    if field in SNAPSHOT_FIELDS:
        return np.asarray(snap.field(field), dtype=float)
    raise ValueError("unknown field %r (allowed: %s)" % (field, ", ".join(SNAPSHOT_FIELDS)))


def _dot_size(n: int) -> float:
    return float(np.clip(3.0e4 / max(n, 1), 0.3, 12.0))


def _visible(pos: np.ndarray, xlim: Optional[Tuple[float, float]], ylim: Optional[Tuple[float, float]]) -> int:
    """How many particles fall inside the axis limits: a zoomed view's dots are sized by these,
    not by the whole flume's count (90k at l0 = 0.005: dots a tenth of the spacing)."""
    inside = np.ones(len(pos), dtype=bool)
    if xlim is not None:
        inside &= (pos[:, 0] >= xlim[0]) & (pos[:, 0] <= xlim[1])
    if ylim is not None:
        inside &= (pos[:, 1] >= ylim[0]) & (pos[:, 1] <= ylim[1])
    return int(np.count_nonzero(inside))


def plot_snapshot(snap: Snapshot, out: str, field: str = "pressure",
                  xlim: Optional[Tuple[float, float]] = None, ylim: Optional[Tuple[float, float]] = None,
                  title: Optional[str] = None, clim: Optional[Tuple[float, float]] = None) -> str:
    """Particles as small dots coloured by a field.

    For ``pressure``, ``speed`` and ``free_surface`` only the fluid is coloured and wall and
    dummy particles are grey. ``kind`` and ``owner_rank`` colour every particle (categorical).

    Parameters
    ----------
    snap : Snapshot
        The snapshot (``Run.snapshot(i)`` or ``read_snapshot(path)``).
    out : str
        Output image path.
    field : str
        ``"pressure"``, ``"speed"``, ``"kind"``, ``"free_surface"`` or ``"owner_rank"``.
    xlim, ylim : (float, float), optional
        Axis limits [m]; default: the particle bounding box.
    title : str, optional
        Default: the field, time and step.
    clim : (float, float), optional
        Colour range of a continuous field (used by ``render_movie`` to keep frames comparable).

    Returns
    -------
    str
        ``out``.
    """
    if field not in SNAPSHOT_FIELDS:
        raise ValueError("unknown field %r (allowed: %s)" % (field, ", ".join(SNAPSHOT_FIELDS)))
    label, cmap_name = SNAPSHOT_FIELDS[field]
    values = snapshot_field(snap, field)
    pos = snap.position
    s = _dot_size(_visible(pos, xlim, ylim))
    fig, ax = plt.subplots(figsize=(8, 5))
    if field in ("kind", "owner_rank", "gid") or snap.kind is None:
        colored = np.ones(len(pos), dtype=bool)
    else:
        colored = snap.kind == 0
        solid = ~colored
        ax.scatter(pos[solid, 0], pos[solid, 1], s=s, c="0.6", linewidths=0, label="wall / dummy")
    v = values[colored]
    if field == "kind":
        cmap = ListedColormap(["tab:blue", "0.25", "0.65"])
        norm = BoundaryNorm([-0.5, 0.5, 1.5, 2.5], cmap.N)
        sc = ax.scatter(pos[colored, 0], pos[colored, 1], s=s, c=v, cmap=cmap, norm=norm, linewidths=0)
        cb = fig.colorbar(sc, ax=ax, ticks=[0, 1, 2])
        cb.ax.set_yticklabels(list(_KIND_NAMES))
    elif field == "free_surface":
        cmap = ListedColormap(["tab:blue", "tab:orange"])
        norm = BoundaryNorm([-0.5, 0.5, 1.5], cmap.N)
        sc = ax.scatter(pos[colored, 0], pos[colored, 1], s=s, c=v, cmap=cmap, norm=norm, linewidths=0)
        cb = fig.colorbar(sc, ax=ax, ticks=[0, 1])
        cb.ax.set_yticklabels(["interior", "surface"])
    elif field == "owner_rank":
        nranks = int(np.max(values)) + 1 if len(values) else 1
        base = plt.get_cmap("tab20")
        cmap = ListedColormap([base(k % 20) for k in range(nranks)])
        norm = BoundaryNorm(np.arange(nranks + 1) - 0.5, cmap.N)
        sc = ax.scatter(pos[colored, 0], pos[colored, 1], s=s, c=v, cmap=cmap, norm=norm, linewidths=0)
        cb = fig.colorbar(sc, ax=ax, ticks=np.arange(nranks) if nranks <= 20 else None)
    else:
        vmin, vmax = clim if clim is not None else (None, None)
        sc = ax.scatter(pos[colored, 0], pos[colored, 1], s=s, c=v, cmap=cmap_name,
                        vmin=vmin, vmax=vmax, linewidths=0)
        cb = fig.colorbar(sc, ax=ax)
    cb.set_label(label)
    ax.set_aspect("equal")
    if xlim is not None:
        ax.set_xlim(*xlim)
    if ylim is not None:
        ax.set_ylim(*ylim)
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_title(title if title is not None else "%s, t = %.4g s (step %d)" % (field, snap.time, snap.step))
    return _save(fig, out)


def plot_hydrostatic(snap: Snapshot, out: str, rho: float = 1000.0, g: float = G) -> str:
    """Pressure against depth h - y for fluid and wall particles, with the line rho g (h - y).

    Wall particles flagged free surface (dry walls, excluded by ``validation.hydrostatic_error``)
    are drawn in grey.

    h is the mean height of the free-surface fluid particles (as in
    ``validation.hydrostatic_error``).

    Parameters
    ----------
    snap : Snapshot
    out : str
        Output image path.
    rho : float
        Density [kg/m³].
    g : float
        Gravity magnitude [m/s²].

    Returns
    -------
    str
        ``out``.
    """
    fluid = snap.kind == 0
    surface = fluid & (snap.free_surface == 1)
    if not np.any(surface):
        raise ValueError("snapshot has no free-surface fluid particle: no surface level")
    h = float(np.mean(snap.position[surface, 1]))
    depth = h - snap.position[:, 1]
    wall = snap.kind == 1
    wet = wall & (snap.free_surface == 0)
    dry = wall & (snap.free_surface != 0)
    fig, ax = plt.subplots(figsize=(6.5, 4.5))
    ax.plot(depth[fluid & ~surface], snap.pressure[fluid & ~surface], ".", ms=2.5, color="tab:blue",
            label="fluid (interior)")
    ax.plot(depth[surface], snap.pressure[surface], ".", ms=3.0, color="tab:cyan", label="fluid (free surface)")
    ax.plot(depth[wet], snap.pressure[wet], "x", ms=3.5, color="tab:red", label="wall (wet)")
    if np.any(dry):
        ax.plot(depth[dry], snap.pressure[dry], "x", ms=3.0, color="0.65", label="wall (dry)")
    sel = fluid | wet
    d = np.linspace(min(0.0, depth[sel].min()), depth[sel].max(), 50)
    ax.plot(d, rho * g * d, "k-", lw=1.2, label=r"$\rho g (h - y)$")
    ax.set_xlabel("depth h - y [m]  (h = %.4g m)" % h)
    ax.set_ylabel("pressure p [Pa]")
    ax.set_title("hydrostatic pressure, t = %.4g s" % snap.time)
    ax.grid(alpha=0.3)
    ax.legend(fontsize="small", loc="upper left")
    fig.tight_layout()
    return _save(fig, out)


def render_movie(run: Run, out_mp4: str, field: str = "pressure", fps: int = 10,
                 frames_dir: Optional[str] = None) -> Optional[str]:
    """Render every snapshot to a PNG frame and encode them into a movie with ffmpeg.

    Axis limits and (for continuous fields) the colour range are fixed over all frames.

    Parameters
    ----------
    run : Run
    out_mp4 : str
        Movie path.
    field : str
        Field to colour by (see ``plot_snapshot``).
    fps : int
        Frames per second.
    frames_dir : str, optional
        Keep the PNG frames there (they are rendered even without ffmpeg). Default: a temporary
        directory that is removed.

    Returns
    -------
    str or None
        ``out_mp4``, or None (with the reason on stderr) when ffmpeg is missing, there are no
        snapshots, or ffmpeg fails.
    """
    files = run.snapshot_files()
    ffmpeg = shutil.which("ffmpeg")
    if not files:
        print("render_movie: no snapshots in %s, no movie written" % run.path, file=sys.stderr)
        return None
    if ffmpeg is None and frames_dir is None:
        print("render_movie: ffmpeg not found on PATH, no movie written (pass frames_dir to keep PNG frames)",
              file=sys.stderr)
        return None
    snaps = [read_snapshot(f) for f in files]
    allpos = np.concatenate([s.position for s in snaps])
    pad = 0.02 * max(np.ptp(allpos[:, 0]), np.ptp(allpos[:, 1]), 1e-12)
    xlim = (allpos[:, 0].min() - pad, allpos[:, 0].max() + pad)
    ylim = (allpos[:, 1].min() - pad, allpos[:, 1].max() + pad)
    clim = None
    if field in ("pressure", "speed"):
        vals = np.concatenate([snapshot_field(s, field)[s.kind == 0] for s in snaps])
        if len(vals):
            clim = (float(vals.min()), float(vals.max()))
    tmp = None
    if frames_dir is None:
        tmp = tempfile.mkdtemp(prefix="cpm_frames_")
        frames_dir = tmp
    os.makedirs(frames_dir, exist_ok=True)
    try:
        for k, s in enumerate(snaps):
            plot_snapshot(s, os.path.join(frames_dir, "frame_%05d.png" % k), field=field,
                          xlim=xlim, ylim=ylim, clim=clim)
        if ffmpeg is None:
            print("render_movie: ffmpeg not found on PATH, no movie written; frames are in %s" % frames_dir,
                  file=sys.stderr)
            return None
        os.makedirs(os.path.dirname(os.path.abspath(out_mp4)), exist_ok=True)
        cmd = [ffmpeg, "-y", "-loglevel", "error", "-framerate", str(fps),
               "-i", os.path.join(frames_dir, "frame_%05d.png"),
               "-vf", "pad=ceil(iw/2)*2:ceil(ih/2)*2", "-pix_fmt", "yuv420p", out_mp4]
        proc = subprocess.run(cmd, capture_output=True, text=True)
        if proc.returncode != 0 or not os.path.exists(out_mp4):
            print("render_movie: ffmpeg failed (exit %d): %s" % (proc.returncode, proc.stderr.strip()),
                  file=sys.stderr)
            return None
        return out_mp4
    finally:
        if tmp is not None:
            shutil.rmtree(tmp, ignore_errors=True)
