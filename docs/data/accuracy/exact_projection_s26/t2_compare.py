"""T2's headline results of run directories side by side, each as a change from the first.
Usage: python3 t2_compare.py RUN RUN ..."""
import json, sys
keys = ["g1.eta_max", "g22.eta_max", "g28.eta_max", "g37.eta_max", "g40.eta_max", "p1.p_max", "p3.p_max", "p7.p_max", "seaward.FH_max", "seaward.FH_total_max",
        "overtopping.volume", "overtopping.ke"]
runs = {d: json.load(open(d + "/summary.json")) for d in sys.argv[1:]}
for d, s in runs.items():
    print(d, s["status"], "steps", s["steps"], "wall %.0f s" % s["wall_time_s"], "ppe its %.2f" % s["ppe"]["mean_iterations"], "pen", s["penetrations"], "removed", s["removed_particles"], "pushes", s.get("wall_pushes"))
base = runs[sys.argv[1]]["results"]
for k in keys:
    print(f"{k:24s}", "  ".join(f"{runs[d]['results'][k]:.5g} ({runs[d]['results'][k] / base[k] - 1:+.1%})" for d in runs))
