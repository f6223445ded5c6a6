"""Command line for cpm-petsc post-processing: ``python3 -m cpmflume <command> ...``.

Exit codes: 0 success, 1 a check failed (``compare: FAIL``, no sloshing period found),
2 usage error or a missing / invalid run directory.
"""
from __future__ import annotations

import argparse
from pathlib import Path
import json
import math
import os
import signal
import sys
from typing import Callable, Dict, List, Optional, Sequence, Tuple

import numpy as np

from .run import Run, Snapshot, load_run, wall_time
from .seawall import PEAK_WINDOW

#: Columns that ``compare`` leaves out unless asked for: the abscissa and solver diagnostics.
COMPARE_SKIP = ("t", "step", "dt", "ppe_iterations", "imbalance")


class CLIError(Exception):
    """A user-facing error; ``main`` prints it and exits with ``code``."""

    def __init__(self, message: str, code: int = 2) -> None:
        super().__init__(message)
        self.code = code


# ----------------------------------------------------------------------------------------------
# helpers


def open_run(path: str) -> Run:
    """Load a run directory, turning every problem into a ``CLIError`` (exit code 2).

    Parameters
    ----------
    path : str
        Run directory written by ``cpm_petsc -out DIR``.

    Returns
    -------
    Run
    """
    if not os.path.isdir(path):
        raise CLIError("run directory %s: not found (or not a directory)" % path)
    for name in ("summary.json", "timeseries.csv"):
        if not os.path.isfile(os.path.join(path, name)) and not os.path.isfile(os.path.join(path, name + ".gz")):
            raise CLIError("run directory %s: no %s (not a cpm_petsc output directory?)" % (path, name))
    try:
        run = load_run(path)
    except json.JSONDecodeError as e:
        raise CLIError("run directory %s: summary.json is not valid JSON: %s" % (path, e))
    except Exception as e:  # csv / yaml / value errors of a damaged run
        raise CLIError("run directory %s: cannot load: %s: %s" % (path, type(e).__name__, e))
    if not isinstance(run.summary, dict):
        raise CLIError("run directory %s: summary.json is not a JSON object" % path)
    if "t" not in run.series:
        raise CLIError("run directory %s: timeseries.csv has no 't' column" % path)
    return run


def open_snapshot(run: Run, index: int) -> Snapshot:
    """Snapshot ``index`` of ``run`` (negative counts from the end), or a ``CLIError``."""
    files = run.snapshot_files()
    if not files:
        raise CLIError("run directory %s: no snapshots/snap_*.h5" % run.path)
    if not -len(files) <= index < len(files):
        raise CLIError("snapshot index %d out of range (%s has %d snapshots)" % (index, run.path, len(files)))
    try:
        return run.snapshot(index)
    except Exception as e:
        raise CLIError("cannot read %s: %s: %s" % (files[index], type(e).__name__, e))


def _columns(text: Optional[str]) -> Optional[List[str]]:
    if text is None:
        return None
    cols = [c.strip() for c in text.split(",") if c.strip()]
    if not cols:
        raise CLIError("--columns is empty")
    return cols


def _pair(text: Optional[str]) -> Optional[Tuple[float, float]]:
    if text is None:
        return None
    try:
        a, b = (float(v) for v in text.split(","))
    except ValueError:
        raise CLIError("expected two numbers 'LO,HI', got %r" % text)
    return a, b


def _fmt(v: object) -> str:
    if v is None:
        return "-"
    if isinstance(v, bool):
        return str(v)
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if math.isnan(v) or math.isinf(v):
            return str(v)
        return "%.6g" % v
    return str(v)


def _table(header: Sequence[str], rows: Sequence[Sequence[str]]) -> str:
    widths = [max(len(str(x)) for x in col) for col in zip(header, *rows)]
    lines = ["  ".join(str(x).ljust(w) for x, w in zip(header, widths)).rstrip()]
    lines.append("  ".join("-" * w for w in widths))
    lines += ["  ".join(str(x).ljust(w) for x, w in zip(r, widths)).rstrip() for r in rows]
    return "\n".join(lines)


def _case_physics(run: Run) -> Tuple[float, float]:
    """(rho, |g|) from the resolved case, defaults 1000 and 9.81."""
    fluid = (run.case or {}).get("fluid") or {}
    rho = float(fluid.get("density", 1000.0))
    grav = fluid.get("gravity", [0.0, -9.81])
    g = float(np.hypot(*grav)) if isinstance(grav, (list, tuple)) and len(grav) == 2 else 9.81
    return rho, g


# ----------------------------------------------------------------------------------------------
# commands


def cmd_summary(args: argparse.Namespace) -> int:
    """Table of the main summary numbers and every results entry, one column per run."""
    runs = [open_run(p) for p in args.runs]
    from .plots import run_labels

    names = run_labels(runs)

    def get(s: Dict, *keys: str) -> object:
        for k in keys:
            if not isinstance(s, dict) or k not in s:
                return None
            s = s[k]
        return s

    def particles(s: Dict) -> str:
        p = s.get("particles") or {}
        return "%s/%s/%s -> %s" % tuple(_fmt(p.get(k)) for k in ("fluid", "wall", "dummy", "fluid_final"))

    rows: List[List[str]] = []
    fixed: List[Tuple[str, Callable[[Dict], object]]] = [
        ("case", lambda s: s.get("case")),
        ("ranks", lambda s: s.get("ranks")),
        ("particles f/w/d -> fluid_final", particles),
        ("steps", lambda s: s.get("steps")),
        ("t_end [s]", lambda s: s.get("t_end")),
        ("wall time [s], all segments", wall_time),
        ("particle-steps/s/core", lambda s: s.get("particle_steps_per_s_per_core")),
        ("PPE mean iterations", lambda s: get(s, "ppe", "mean_iterations")),
        ("status", lambda s: s.get("status")),
        ("failure", lambda s: s.get("failure")),
    ]
    for label, fn in fixed:
        vals = [fn(r.summary) for r in runs]
        if label == "failure" and all(v is None for v in vals):
            continue
        rows.append([label] + [_fmt(v) for v in vals])
    keys: List[str] = []
    for r in runs:
        for k in (r.summary.get("results") or {}):
            if k not in keys:
                keys.append(k)
    for k in keys:
        rows.append([k] + [_fmt((r.summary.get("results") or {}).get(k)) for r in runs])
    print(_table(["run"] + names, rows))
    return 0


def cmd_plot(args: argparse.Namespace) -> int:
    """Overlay time series columns of one or several runs."""
    from .plots import plot_series

    runs = [open_run(p) for p in args.runs]
    labels = _columns(args.labels) if args.labels else None
    try:
        out = plot_series(runs, _columns(args.columns), args.out, labels=labels)
    except ValueError as e:
        raise CLIError(str(e))
    print("wrote %s" % out)
    return 0


def cmd_snapshot(args: argparse.Namespace) -> int:
    """Plot one snapshot coloured by a field."""
    from .plots import plot_snapshot

    run = open_run(args.run)
    snap = open_snapshot(run, args.index)
    out = plot_snapshot(snap, args.out, field=args.field, xlim=_pair(args.xlim), ylim=_pair(args.ylim),
                        title=args.title)
    print("wrote %s (t = %.6g s, step %d, %d particles)" % (out, snap.time, snap.step, len(snap.position)))
    return 0


def cmd_dambreak(args: argparse.Namespace) -> int:
    """Dam break against Martin & Moyce: plot and front lead at T = 1, 1.5, 2, 2.5."""
    from .plots import plot_dam_break, run_labels
    from .validation import column_height, dam_break_front

    if args.a <= 0:
        raise CLIError("--a must be > 0")
    runs = [open_run(p) for p in args.runs]
    for r in runs:
        if args.probe not in r.series:
            raise CLIError("run %s has no column %s (columns: %s)" % (r.path, args.probe, ", ".join(r.series)))
    names = run_labels(runs)
    at = (1.0, 1.5, 2.0, 2.5)
    keys = ["lead_T%.1f" % q for q in at]
    rows = []
    for r, n in zip(runs, names):
        lead = dam_break_front(r, args.a, g=args.g, probe=args.probe, at=at)
        rows.append([n] + [("%+.2f%%" % (100 * lead[k])) if k in lead else "-" for k in keys])
    print("front lead (Z - Z_MM) / Z_MM, T = t sqrt(2g/a), a = %g m:" % args.a)
    print(_table(["run"] + ["T=%.1f" % q for q in at], rows))
    crows = []
    for r, n in zip(runs, names):
        if args.column_probe in r.series:
            err = column_height(r, args.a, g=args.g, probe=args.column_probe)
            crows.append([n] + [("%+.2f%%" % (100 * err[k])) if k in err else "-"
                                for k in ("column_err_tau%.1f" % q for q in (1.0, 1.5, 2.0))])
    if crows:
        print("column height error (H - H_MM) / H_MM, tau = t sqrt(g/a):")
        print(_table(["run", "tau=1.0", "tau=1.5", "tau=2.0"], crows))
    if args.out:
        out = plot_dam_break(runs, args.a, args.out, g=args.g, front_probe=args.probe,
                             column_probe=args.column_probe)
        print("wrote %s" % out)
    return 0


def cmd_hydrostatic(args: argparse.Namespace) -> int:
    """Hydrostatic pressure error of a snapshot (default the last) and its p(depth) plot."""
    from .plots import plot_hydrostatic
    from .validation import hydrostatic_error

    run = open_run(args.run)
    snap = open_snapshot(run, args.index)
    rho, g = _case_physics(run)
    rho = args.rho if args.rho is not None else rho
    g = args.g if args.g is not None else g
    if not np.any((snap.kind == 0) & (snap.free_surface == 1)):
        raise CLIError("snapshot has no free-surface fluid particle: no surface level", code=1)
    err = hydrostatic_error(snap, rho=rho, g=g)
    print("hydrostatic check, t = %.6g s (step %d), rho = %g kg/m^3, g = %g m/s^2:" % (snap.time, snap.step, rho, g))
    for k, v in err.items():
        print("  %-26s %s" % (k, _fmt(v)))
    if args.out:
        print("wrote %s" % plot_hydrostatic(snap, args.out, rho=rho, g=g))
    return 0


def cmd_sloshing(args: argparse.Namespace) -> int:
    """First-mode sloshing period from a wall gauge against linear theory."""
    from .validation import sloshing_period, sloshing_theory

    run = open_run(args.run)
    if args.probe is None:
        # a surface_mode probe's amplitude if the run has one (the whole surface, not one wall's column)
        modes = [c for c in run.series if c.endswith(".amplitude")]
        args.probe = modes[0] if modes else "left.h"
    if args.probe not in run.series:
        raise CLIError("run %s has no column %s (columns: %s)" % (run.path, args.probe, ", ".join(run.series)))
    if args.length <= 0 or args.depth <= 0:
        raise CLIError("--length and --depth must be > 0")
    level = args.level if args.level is not None else (0.0 if args.probe.endswith(".amplitude") else args.depth)
    res = sloshing_period(run, args.probe, level)
    theory = sloshing_theory(args.length, args.depth, g=args.g)
    period = res["period"]
    print("sloshing, probe %s, mean level %g m, L = %g m, depth = %g m:" % (args.probe, level, args.length, args.depth))
    print("  crossings          %d" % int(res["crossings"]))
    print("  period measured    %.9g s" % period)
    print("  period theory      %.9g s" % theory)
    if not np.isfinite(period):
        print("sloshing: fewer than 3 mean-level crossings, no period", file=sys.stderr)
        return 1
    print("  relative error     %+.3f%%" % (100 * (period - theory) / theory))
    print("  decay per period   %s" % _fmt(res.get("decay_per_period")))
    return 0


def compare_series(a: Run, b: Run, columns: Optional[Sequence[str]] = None,
                   rtol: float = 1e-3, atol: float = 0.0) -> Tuple[bool, List[Dict[str, object]], List[str]]:
    """Compare the time series of two runs.

    B is interpolated linearly onto A's times. For each column: the max absolute difference and
    the relative L2 difference ||a - b|| / ||a|| (||b|| if ||a|| = 0; 0 if both are 0).

    Parameters
    ----------
    a, b : Run
        The reference and the candidate run.
    columns : sequence of str, optional
        Columns to compare. Default: every common column except ``COMPARE_SKIP``.
    rtol : float
        A column passes when its relative L2 difference is <= rtol (and every value is finite).
    atol : float
        ... or when its largest absolute difference is <= atol (columns that stay near zero,
        such as a dry gauge, have no meaningful relative difference).

    Returns
    -------
    ok : bool
        True when every column passes, the time ranges agree and there is something to compare.
    rows : list of dict
        ``column, max_abs, rel_l2, ok`` per column.
    notes : list of str
        Reasons for a failure and other remarks.
    """
    notes: List[str] = []
    ok = True
    ta, tb = a.series["t"], b.series["t"]
    if len(ta) == 0 or len(tb) == 0:
        return False, [], ["empty time series (A has %d rows, B has %d)" % (len(ta), len(tb))]
    span = max(ta[-1] - ta[0], tb[-1] - tb[0], 1e-300)
    tol_t = 1e-6 * span
    if abs(ta[0] - tb[0]) > tol_t or abs(ta[-1] - tb[-1]) > tol_t:
        ok = False
        notes.append("time ranges differ: A [%g, %g] s, B [%g, %g] s" % (ta[0], ta[-1], tb[0], tb[-1]))
    if columns is None:
        cols = [c for c in a.series if c in b.series and c not in COMPARE_SKIP]
        only_a = [c for c in a.series if c not in b.series]
        only_b = [c for c in b.series if c not in a.series]
        if only_a:
            notes.append("only in A (not compared): %s" % ", ".join(only_a))
        if only_b:
            notes.append("only in B (not compared): %s" % ", ".join(only_b))
    else:
        cols = list(columns)
        absent = [c for c in cols if c not in a.series or c not in b.series]
        if absent:
            ok = False
            notes.append("requested column(s) missing in A or B: %s" % ", ".join(absent))
        cols = [c for c in cols if c not in absent]
    if not cols:
        return False, [], notes + ["no common columns to compare"]
    # A's times inside B's range (np.interp would clamp outside it)
    inside = (ta >= tb[0] - tol_t) & (ta <= tb[-1] + tol_t)
    rows: List[Dict[str, object]] = []
    for c in cols:
        va = a.series[c][inside]
        vb = np.interp(ta[inside], tb, b.series[c])
        if not (np.all(np.isfinite(va)) and np.all(np.isfinite(b.series[c]))):
            rows.append({"column": c, "max_abs": float("nan"), "rel_l2": float("nan"), "ok": False})
            ok = False
            continue
        d = va - vb
        na, nb, nd = (float(np.linalg.norm(v)) for v in (va, vb, d))
        denom = na if na > 0 else nb
        rel = nd / denom if denom > 0 else 0.0
        max_abs = float(np.max(np.abs(d))) if len(d) else 0.0
        col_ok = rel <= rtol or max_abs <= atol
        ok = ok and col_ok
        rows.append({"column": c, "max_abs": max_abs, "rel_l2": rel, "ok": col_ok})
    return ok, rows, notes


def cmd_compare(args: argparse.Namespace) -> int:
    """Compare two runs' time series; prints ``compare: PASS`` (exit 0) or ``compare: FAIL`` (exit 1)."""
    if not args.rtol >= 0:
        raise CLIError("--rtol must be >= 0")
    a, b = open_run(args.run_a), open_run(args.run_b)
    if not args.atol >= 0:
        raise CLIError("--atol must be >= 0")
    ok, rows, notes = compare_series(a, b, _columns(args.columns), rtol=args.rtol, atol=args.atol)
    print("A = %s\nB = %s (interpolated onto A's %d times), rtol = %g on the relative L2 difference, atol = %g on the largest"
          % (a.path, b.path, len(a.series["t"]), args.rtol, args.atol))
    if rows:
        print(_table(["column", "max |A-B|", "rel L2", "verdict"],
                     [[r["column"], "%.3e" % r["max_abs"], "%.3e" % r["rel_l2"], "ok" if r["ok"] else "FAIL"]
                      for r in rows]))
    for n in notes:
        print("note: %s" % n)
    print("compare: %s" % ("PASS" if ok else "FAIL"))
    return 0 if ok else 1


def cmd_seawall(args: argparse.Namespace) -> int:
    """Headline numbers and plots of seawall runs (flume.md quantities)."""
    from .seawall import headline, plot_seawall

    runs = [open_run(p) for p in args.runs]
    heads = [headline(r, window=args.window) for r in runs]
    keys = [k for k in heads[0] if all(k in h for h in heads)]
    print(_table(["quantity"] + [os.path.basename(os.path.normpath(r.path)) for r in runs],
                 [[k] + [_fmt(h[k]) for h in heads] for k in keys]))
    if args.out:
        for path in plot_seawall(runs, args.out, labels=_columns(args.labels) if args.labels else None,
                                 snapshots=not args.no_snapshots):
            print("wrote", path)
    return 0


def cmd_movie(args: argparse.Namespace) -> int:
    """Render all snapshots to a movie (needs ffmpeg; otherwise says so and exits 0)."""
    from .plots import render_movie

    run = open_run(args.run)
    if not run.snapshot_files():
        raise CLIError("run directory %s: no snapshots/snap_*.h5" % run.path)
    out = render_movie(run, args.out, field=args.field, fps=args.fps, frames_dir=args.frames_dir)
    if out is None:
        print("movie: not written (see message above)")
    else:
        print("wrote %s" % out)
    return 0


def cmd_ppe(args: argparse.Namespace) -> int:
    """Try KSP/PC choices on a dumped PPE system (petsc4py; run under mpirun for parallel)."""
    from .ppe import DEFAULT_SOLVERS, compare_solvers

    for path in (args.matrix, args.rhs):
        if not os.path.exists(path):
            raise CLIError("%s: no such file (dump it with -ppe_ksp_view_mat binary:A.bin -ppe_ksp_view_rhs binary:b.bin)" % path)
    options = {}
    for item in args.option or []:
        key, sep, value = item.partition("=")
        if not sep or not key:
            raise CLIError("--option %r: expected KEY=VALUE (a PETSc option without the leading '-')" % item)
        options[key.lstrip("-")] = value
    try:
        n, nnz, results = compare_solvers(args.matrix, args.rhs, args.solver or DEFAULT_SOLVERS, rtol=args.rtol,
                                          options=options, max_it=args.max_it)
    except ValueError as e:
        raise CLIError(str(e))
    from mpi4py import MPI

    if MPI.COMM_WORLD.rank == 0:
        print("system: %d rows, %d nonzeros, %d rank(s); rtol %g from x = 0" % (n, nnz, MPI.COMM_WORLD.size, args.rtol))
        print(_table(["ksp", "pc", "its", "reason", "setup [s]", "solve [s]", "||b-Ax||/||b||"],
                     [[r.ksp, r.pc, str(r.iterations), r.reason, "%.4f" % r.setup_s, "%.4f" % r.solve_s, "%.2e" % r.residual]
                      for r in results]))
    return 0 if all(r.converged for r in results) else 1


def cmd_sweep(args: argparse.Namespace) -> int:
    """Sweeps: list, run (locally), slurm (job array), task (one array task), table (aggregate)."""
    from . import sweep as sw

    try:
        sweep = sw.load_sweep(args.sweep, out=args.out)
    except sw.SweepError as e:
        raise CLIError(str(e))
    exe = Path(args.exe).resolve() if getattr(args, "exe", None) else sw.DEFAULT_EXE
    if args.action in ("run", "task", "slurm") and not exe.exists():
        raise CLIError("%s: not built (run tools/setup.sh)" % exe)
    if args.action == "list":
        print(_table(["run", "state", "command"], [[r.name, sw.run_state(sweep, r), " ".join(sw.command(sweep, r, args.ranks, exe))]
                                                  for r in sweep.runs]))
        return 0
    if args.action == "run":
        try:
            res = sw.run_local(sweep, ranks=args.ranks, parallel=args.parallel, exe=exe, only=_columns(args.only) if args.only else None)
        except sw.SweepError as e:
            raise CLIError(str(e))
        return 0 if all(v in sw.FINISHED for v in res.values()) else 1
    if args.action == "task":
        if not 0 <= args.index < len(sweep.runs):
            raise CLIError("--index %d: the sweep has runs 0 .. %d" % (args.index, len(sweep.runs) - 1))
        r = sweep.runs[args.index]
        rc, wall = sw.execute(sweep, r, args.ranks, exe, launcher=("srun",) if args.srun else ("mpirun",))
        state = sw.run_state(sweep, r)
        print("%s: %s (exit %d, %.1f s)" % (r.name, state, rc, wall))
        return 0 if state in sw.FINISHED else 1
    if args.action == "slurm":
        script, todo = sw.slurm_script(sweep, args.ranks, args.time, args.partition, exe, extra=args.sbatch or [])
        print("wrote %s: %d of %d runs to do" % (script, len(todo), len(sweep.runs)))
        if todo and args.submit:
            try:
                job = sw.submit_slurm(script, todo, args.max_parallel)
            except sw.SweepError as e:
                raise CLIError(str(e))
            print("submitted job %s (array %s)" % (job, ",".join(map(str, todo))))
        return 0
    if args.action == "archive":
        if not args.to:
            raise CLIError("sweep archive needs --to DIR")
        try:
            names = sw.archive(sweep, Path(args.to))
        except sw.SweepError as e:
            raise CLIError(str(e))
        print("archived %d finished run(s) of %d into %s%s" % (len(names), len(sweep.runs), args.to, (": " + ", ".join(names)) if names else ""))
        return 0
    if args.action == "accuracy":
        if not args.reference or not args.columns:
            raise CLIError("sweep accuracy needs --reference RUN and --columns a,b")
        cols = _columns(args.columns)
        try:
            rows = sw.accuracy_vs_cost(sweep, args.reference, cols, time_column=args.time_column, window=args.window)
        except sw.SweepError as e:
            raise CLIError(str(e))
        out = Path(args.table_dir) if args.table_dir else sweep.out
        csv_path, md_path = sw.write_tables(rows, out)
        print(md_path.read_text())
        print("wrote %s and %s" % (csv_path, md_path))
        print("wrote %s" % sw.plot_pareto(rows, cols, out / "pareto.png", args.reference, cost=args.cost))
        return 0
    # table
    rows = sw.collect(sweep)
    out = Path(args.table_dir) if args.table_dir else sweep.out
    csv_path, md_path = sw.write_tables(rows, out)
    print(md_path.read_text())
    print("wrote %s and %s" % (csv_path, md_path))
    if args.plots:
        for f in sw.plot_study(rows, out, case_key=args.case_key, section_key=args.section_key):
            print("wrote %s" % f)
        print("wrote %s" % sw.write_study_tables(rows, out, case_key=args.case_key, section_key=args.section_key))
    return 0


def cmd_stability(args: argparse.Namespace) -> int:
    """Stability verdicts of runs (cpmflume/stability.py); exit 1 if any is unstable."""
    from .stability import verdicts

    for p in args.runs:
        if not os.path.exists(os.path.join(p, "summary.json")):
            raise CLIError("%s: no summary.json" % p)
    rows = verdicts(args.runs)
    cols = ["case", "status", "stable", "steps", "t_end", "penetrations", "removed", "lost", "cfl_breaches", "ke_max", "energy_bound",
            "density_error", "wall_s", "cause"]
    print(_table(["run"] + cols, [[os.path.basename(os.path.normpath(p))] + [_fmt(r.get(c, "")) for c in cols] for p, r in zip(args.runs, rows)]))
    return 0 if all(r["stable"] for r in rows) else 1


# ----------------------------------------------------------------------------------------------


def build_parser() -> argparse.ArgumentParser:
    """The argparse parser with every subcommand."""
    from .plots import SNAPSHOT_FIELDS

    p = argparse.ArgumentParser(prog="python3 -m cpmflume",
                                description="Post-processing of cpm-petsc run directories.")
    sub = p.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True

    s = sub.add_parser("summary", help="table of summary.json numbers and results of one or more runs")
    s.add_argument("runs", nargs="+", metavar="RUN")
    s.set_defaults(func=cmd_summary)

    s = sub.add_parser("plot", help="overlay time series columns")
    s.add_argument("runs", nargs="+", metavar="RUN")
    s.add_argument("--columns", required=True, help="comma-separated columns, e.g. front.x,energy.ke")
    s.add_argument("--labels", help="comma-separated legend labels, one per run")
    s.add_argument("--out", required=True, help="output image (PNG)")
    s.set_defaults(func=cmd_plot)

    s = sub.add_parser("snapshot", help="plot particles of one snapshot")
    s.add_argument("run", metavar="RUN")
    s.add_argument("--index", type=int, default=-1, help="snapshot index, negative from the end (default -1)")
    s.add_argument("--field", default="pressure", choices=list(SNAPSHOT_FIELDS))
    s.add_argument("--xlim", help="LO,HI [m]")
    s.add_argument("--ylim", help="LO,HI [m]")
    s.add_argument("--title")
    s.add_argument("--out", required=True)
    s.set_defaults(func=cmd_snapshot)

    s = sub.add_parser("dambreak", help="dam break against Martin & Moyce")
    s.add_argument("runs", nargs="+", metavar="RUN")
    s.add_argument("--a", type=float, required=True, help="initial column width a [m]")
    s.add_argument("--g", type=float, default=9.81, help="gravity [m/s^2] (default 9.81)")
    s.add_argument("--probe", default="front.x", help="front column (default front.x)")
    s.add_argument("--column-probe", default="column.h", help="column-height column (default column.h)")
    s.add_argument("--out", help="output image (PNG); without it only the table is printed")
    s.set_defaults(func=cmd_dambreak)

    s = sub.add_parser("hydrostatic", help="hydrostatic pressure error and p(depth) plot")
    s.add_argument("run", metavar="RUN")
    s.add_argument("--index", type=int, default=-1)
    s.add_argument("--rho", type=float, help="density [kg/m^3] (default: from the resolved case, else 1000)")
    s.add_argument("--g", type=float, help="|gravity| [m/s^2] (default: from the resolved case, else 9.81)")
    s.add_argument("--out", help="output image (PNG)")
    s.set_defaults(func=cmd_hydrostatic)

    s = sub.add_parser("sloshing", help="first-mode sloshing period against linear theory")
    s.add_argument("run", metavar="RUN")
    s.add_argument("--probe", help="standing-wave column: a surface_mode probe's NAME.amplitude (the default if the run has one), or a wall gauge (default then left.h)")
    s.add_argument("--level", type=float, help="mean of the column [m] (default: 0 for an .amplitude, else --depth)")
    s.add_argument("--length", type=float, required=True, help="tank length L [m]")
    s.add_argument("--depth", type=float, required=True, help="still water depth [m]")
    s.add_argument("--g", type=float, default=9.81)
    s.set_defaults(func=cmd_sloshing)

    s = sub.add_parser("compare", help="compare the time series of two runs (exit 0 PASS / 1 FAIL)")
    s.add_argument("run_a", metavar="RUN_A")
    s.add_argument("run_b", metavar="RUN_B")
    s.add_argument("--columns", help="comma-separated columns (default: every common column except %s)"
                   % ", ".join(COMPARE_SKIP))
    s.add_argument("--rtol", type=float, default=1e-3, help="tolerance on the relative L2 difference (default 1e-3)")
    s.add_argument("--atol", type=float, default=0.0, help="a column also passes if max |A-B| <= atol (default 0)")
    s.set_defaults(func=cmd_compare)

    s = sub.add_parser("seawall", help="overtopping, pressures, forces of seawall runs; plots on the lab clock")
    s.add_argument("runs", nargs="+", metavar="RUN")
    s.add_argument("--out", help="directory for the plots (gauges, pressures, forces, overtopping, snapshots)")
    s.add_argument("--labels", help="comma-separated legend labels, one per run")
    s.add_argument("--no-snapshots", action="store_true", help="skip the particle snapshots")
    s.add_argument("--window", type=float, default=PEAK_WINDOW,
                   help="also the peaks of the pressures and forces averaged over this many seconds (default %(default)s; 0: none)")
    s.set_defaults(func=cmd_seawall)

    s = sub.add_parser("movie", help="render snapshots to a movie with ffmpeg")
    s.add_argument("run", metavar="RUN")
    s.add_argument("--out", required=True, help="movie path, e.g. x.mp4")
    s.add_argument("--field", default="pressure", choices=list(SNAPSHOT_FIELDS))
    s.add_argument("--fps", type=int, default=10)
    s.add_argument("--frames-dir", help="keep the PNG frames in this directory")
    s.set_defaults(func=cmd_movie)

    s = sub.add_parser("ppe", help="try KSP/PC choices on a dumped PPE matrix and RHS (petsc4py)")
    s.add_argument("matrix", help="PETSc binary matrix (-ppe_ksp_view_mat binary:A.bin)")
    s.add_argument("rhs", help="PETSc binary vector (-ppe_ksp_view_rhs binary:b.bin)")
    s.add_argument("--solver", action="append", help="KSP:PC, repeatable (default: gmres:hypre, bcgs:hypre, fgmres:hypre, gmres:gamg, gmres:asm)")
    s.add_argument("--option", action="append", help="extra PETSc option KEY=VALUE for every solver, repeatable "
                   "(e.g. pc_hypre_boomeramg_strong_threshold=0.5)")
    s.add_argument("--rtol", type=float, default=1e-8)
    s.add_argument("--max-it", type=int, default=1000)
    s.set_defaults(func=cmd_ppe)

    s = sub.add_parser("stability", help="stability verdicts of runs (completed, no penetration, nothing lost, bounded energy)")
    s.add_argument("runs", nargs="+", metavar="RUN")
    s.set_defaults(func=cmd_stability)

    s = sub.add_parser("sweep", help="parameter sweeps: list | run | slurm | task | table | accuracy | archive (cpmflume/sweep.py)")
    s.add_argument("action", choices=["list", "run", "slurm", "task", "table", "accuracy", "archive"])
    s.add_argument("sweep", metavar="SWEEP.yaml")
    s.add_argument("--out", help="sweep directory (default: the file's sweep.out, else out/sweeps/<name>)")
    s.add_argument("--ranks", type=int, default=1, help="MPI ranks per run (default 1)")
    s.add_argument("--parallel", type=int, default=1, help="run: runs at a time (default 1)")
    s.add_argument("--only", help="run: comma-separated run names, run in this order")
    s.add_argument("--exe", help="cpm_petsc executable (default build/cpm_petsc)")
    s.add_argument("--index", type=int, default=-1, help="task: the run's index (SLURM_ARRAY_TASK_ID)")
    s.add_argument("--srun", action="store_true", help="task: launch with srun instead of mpirun")
    s.add_argument("--time", default="01:00:00", help="slurm: time limit per task (default 01:00:00)")
    s.add_argument("--partition", help="slurm: partition")
    s.add_argument("--max-parallel", type=int, help="slurm: at most this many tasks at once")
    s.add_argument("--sbatch", action="append", help="slurm: an extra #SBATCH line, repeatable (e.g. --sbatch=--mem=4G)")
    s.add_argument("--submit", action="store_true", help="slurm: submit with sbatch (else only write the script)")
    s.add_argument("--to", help="archive: the directory that receives the finished runs' summaries, cases and gzipped time series")
    s.add_argument("--table-dir", help="table: where to write table.csv/.md and plots (default: the sweep directory)")
    s.add_argument("--plots", action="store_true", help="table: the paper's section 4 figures (waves x sections)")
    s.add_argument("--case-key", default="case", help="table --plots: the key whose values are the waves (default: case)")
    s.add_argument("--section-key", default="seawall.slope", help="table --plots: the key whose values are the sections (default: seawall.slope)")
    s.add_argument("--reference", help="accuracy: the run the others are measured against (e.g. the finest), by name or as a run directory")
    s.add_argument("--columns", help="accuracy: comma-separated time series columns, e.g. g22.eta,p7.pdyn")
    s.add_argument("--time-column", default="t", help="accuracy: the clock runs are aligned on (t_lab to compare paddle and direct starts)")
    s.add_argument("--cost", default="core_hours", choices=["core_hours", "particle_steps", "ppe_iterations"],
                   help="accuracy: the Pareto plot's cost axis (default core_hours; the counts do not depend on the machine's load)")
    s.add_argument("--window", type=float, default=PEAK_WINDOW,
                   help="accuracy: also the error of each column's peak averaged over this many seconds (default %(default)s; 0: none)")
    s.set_defaults(func=cmd_sweep)
    return p


def main(argv: Optional[Sequence[str]] = None) -> int:
    """Entry point.

    Parameters
    ----------
    argv : sequence of str, optional
        Arguments without the program name (default ``sys.argv[1:]``).

    Returns
    -------
    int
        Exit code: 0 success, 1 failed check, 2 usage error or bad run directory.
    """
    parser = build_parser()
    try:
        args = parser.parse_args(None if argv is None else list(argv))
    except SystemExit as e:  # argparse: --help (0) or a usage error (2)
        return int(e.code) if isinstance(e.code, int) else 2
    try:
        code = int(args.func(args))
        sys.stdout.flush()  # a short output is still in the buffer: meet a closed pipe here, not at exit
        return code
    except CLIError as e:
        print("error: %s" % e, file=sys.stderr)
        return e.code
    except BrokenPipeError:
        # the reader went away (`... | head`): stop quietly like a Unix filter, and keep Python's
        # exit-time flush of stdout from raising again
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 128 + signal.SIGPIPE


if __name__ == "__main__":
    sys.exit(main())
