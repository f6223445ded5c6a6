#!/usr/bin/env python3
"""Side-by-side Markdown table of seawall runs (docs/seawall.md section 3).

Dynamic pressures and forces are recomputed from the absolute columns as p - p(first sample),
the definition the probes use, so runs written before that definition compare on equal terms.

    /usr/bin/python3 tools/validation/seawall_table.py RUN [RUN ...] [--labels a,b]
"""
import argparse
import os
import sys

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "..", "python"))
from cpmflume.run import load_run, wall_time  # noqa: E402


def rows(run):
    s, summ = run.series, run.summary
    res = summ["results"]
    t = s["t_lab"] if "t_lab" in s else s["t"]
    out = {}
    for g in ("g1", "g3", "g22", "g28"):
        i = int(np.argmax(s[g + ".eta"]))
        out[f"{g} crest [m] (t_lab [s])"] = f"{s[g + '.eta'][i]:.4f} ({t[i]:.2f})"
    for p in ("p1", "p3", "p6", "p7", "p11", "p12"):
        d = s[p + ".p"] - s[p + ".p"][0]
        i = int(np.argmax(d))
        out[f"{p} peak p - p(0) [Pa] (t_lab)"] = f"{d[i]:.0f} ({t[i]:.2f})"
    for f in ("seaward", "lee"):
        for q in ("FH", "FV"):
            d = s[f"{f}.{q}_total"] - s[f"{f}.{q}_total"][0]
            out[f"{f} {q} max / min [N/m]"] = f"{d.max():.1f} / {d.min():.1f}"
    out["overtopping volume [m^3/m] (ratio to V)"] = f"{res['overtopping.volume']:.4f} ({res['overtopping.volume_ratio']:.3f})"
    out["overtopping KE peak [J/m] (ratio to bulge KE)"] = f"{res['overtopping.ke']:.2f} ({res['overtopping.ke_ratio']:.4f})"
    out["overtopping KE density at the peak [J/m^3]"] = f"{res['overtopping.ke_density']:.0f}"
    n = sum(summ["particles"][k] for k in ("fluid", "wall", "dummy"))
    out["particles / steps"] = f"{n} / {summ['steps']}"
    out["wall time [s] on 2 ranks, all segments"] = f"{wall_time(summ):.0f}"
    out["penetrations / removed / wall pushes"] = f"{summ['penetrations']} / {summ['removed_particles']} / {summ.get('wall_pushes', 'n/a')}"
    return out


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("runs", nargs="+")
    ap.add_argument("--labels")
    a = ap.parse_args()
    runs = [load_run(r) for r in a.runs]
    labels = a.labels.split(",") if a.labels else [os.path.basename(os.path.normpath(r)) for r in a.runs]
    tables = [rows(r) for r in runs]
    print("| quantity | " + " | ".join(labels) + " |")
    print("|---|" + "---|" * len(labels))
    for k in tables[0]:
        print(f"| {k} | " + " | ".join(t[k] for t in tables) + " |")


if __name__ == "__main__":
    main()
