#!/usr/bin/env python3
"""When and where two runs of the same case part: a diagnostic for rank-count and build sensitivity.

    /usr/bin/python3 tools/run_divergence.py RUN_A RUN_B [--tmax T] [--columns c1,c2]

RUN_A and RUN_B are output directories (or timeseries.csv[.gz] files). Prints the time at which
the total kinetic energy (column ke.ke, relative to its maximum) first differs by more than
1e-10 ... 5e-2, and the peak and final values of the chosen columns in both. When both
directories have snapshots at the same steps, it also prints, per snapshot, the largest
displacement between the same particle (by id) in the two runs and where it is: the place where
a perturbation is amplified first.
"""
import argparse
import os
import sys

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "python"))
from cpmflume.run import load_run, read_series, read_snapshot  # noqa: E402

THRESHOLDS = (1e-10, 1e-6, 1e-3, 1e-2, 5e-2)


def series(path):
    """The time series of a run directory (run.h5, timeseries.csv or its archived .gz) or file."""
    if os.path.isdir(path):
        return load_run(path).series
    return read_series(path[:-3] if path.endswith(".gz") else path)


def compare_series(a, b, tmax, columns):
    # the runs step adaptively, so their samples differ in time: compare on a common grid
    t_end = min(a["t"][-1], b["t"][-1], tmax)
    t = np.linspace(0.0, t_end, int(round(t_end / 0.01)) + 1)
    ia = {k: np.interp(t, a["t"], v) for k, v in a.items()}
    ib = {k: np.interp(t, b["t"], v) for k, v in b.items()}
    rel = np.abs(ia["ke.ke"] - ib["ke.ke"]) / max(np.abs(ia["ke.ke"]).max(), 1e-300)
    parts = []
    for thr in THRESHOLDS:
        over = rel > thr
        parts.append(f"{thr:g}: " + (f"t = {t[np.argmax(over)]:.2f}" if over.any() else "never"))
    print(f"total KE differs (relative to its peak) by more than " + ", ".join(parts) + f" (t <= {t_end:.2f})")
    for c in columns:
        if c in ia and c in ib:
            # peaks from the samples themselves (the common grid would cut them)
            pa, pb = np.nanmax(a[c][a["t"] <= t_end]), np.nanmax(b[c][b["t"] <= t_end])
            print(f"  {c:22s} peak {pa:.5g} vs {pb:.5g}   at t = {t_end:.2f}: {ia[c][-1]:.5g} vs {ib[c][-1]:.5g}")


def snapshot(path):
    snap = read_snapshot(path)
    order = np.argsort(snap.gid)
    return snap.time, snap.gid[order], snap.position[order], snap.kind[order], snap.free_surface[order]


def compare_snapshots(dir_a, dir_b, tmax):
    names = [os.path.basename(p) for p in load_run(dir_a).snapshot_files()]
    names = [n for n in names if os.path.exists(os.path.join(dir_b, "snapshots", n))]
    if not names:
        return
    print("snapshot   largest displacement between the runs (fluid)     particles apart by > 1e-6 m   surface flags differing")
    for n in names:
        ta, ga, xa, ka, fa = snapshot(os.path.join(dir_a, "snapshots", n))
        tb, gb, xb, kb, fb = snapshot(os.path.join(dir_b, "snapshots", n))
        if ta > tmax:
            break
        if abs(ta - tb) > 1e-9 * max(1.0, abs(ta)):
            print(f"{n}: t = {ta:.4f} in A but {tb:.4f} in B (adaptive steps); skipped")
            continue
        if len(ga) != len(gb) or not np.array_equal(ga, gb):
            print(f"t = {ta:6.2f}: the runs hold different particles (removals); stopping here")
            break
        d = np.hypot(*(xa - xb).T) * (ka == 0)
        k = int(np.argmax(d))
        print(f"t = {ta:6.2f}  {d[k]:9.2e} m at ({xa[k, 0]:.3f}, {xa[k, 1]:.3f}){' surface' if fa[k] else '        '}"
              f"          {int((d > 1e-6).sum()):6d}                        {int((fa != fb).sum()):5d}")


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("run_a")
    ap.add_argument("run_b")
    ap.add_argument("--tmax", type=float, default=np.inf)
    ap.add_argument("--columns", default="g1.eta,g22.eta,p7.pdyn,overtopping.volume,overtopping.ke")
    args = ap.parse_args()
    compare_series(series(args.run_a), series(args.run_b), args.tmax, args.columns.split(","))
    if os.path.isdir(args.run_a) and os.path.isdir(args.run_b):
        compare_snapshots(args.run_a, args.run_b, args.tmax)


if __name__ == "__main__":
    main()
