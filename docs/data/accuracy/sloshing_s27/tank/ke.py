"""The jittered tank's kinetic energy by quarters of the run (docs/validation.md section 2): the
first and last quarter's means and the mean over +-0.5 s around 1, 2, 3, 5, 7 and 9 s; with the
last snapshot's pressure error and largest speed where the run directory has snapshots.
Usage: /usr/bin/python3 ke.py RUN..."""
import os
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "../../../../../python"))
from cpmflume import load_run  # noqa: E402
from cpmflume.validation import hydrostatic_error  # noqa: E402

print("| run | KE, first quarter (J/m) | last quarter | ratio | around 1, 2, 3, 5, 7, 9 s | p error, last snapshot | max |v| |")
print("|---|---|---|---|---|---|---|")
for d in sys.argv[1:]:
    r = load_run(d)
    t, e = r.series["t"], r.series["energy.ke"]
    T = t[-1]
    q1, q4 = e[t < T / 4].mean(), e[t > 3 * T / 4].mean()
    at = " ".join("%.3f" % e[(t > s - 0.5) & (t < s + 0.5)].mean() for s in (1, 2, 3, 5, 7, 9))
    tail = "| | |"
    if r.snapshot_files():
        err = hydrostatic_error(r.snapshot(-1))
        tail = "| %.2f%% | %.3f m/s |" % (100 * err["error_interior"], err["max_speed"])
    print("| %s | %.4f | %.4f | %.0fx | %s %s" % (os.path.basename(d.rstrip("/")), q1, q4, q4 / q1, at, tail))
