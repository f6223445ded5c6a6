"""Print the sloshing table of docs/validation.md section 4 from run directories: the first mode's
period and amplitude decay per period (probe mode1, cpmflume.validation.sloshing_period), against
the damping of the method's time scheme alone, pi w dt b per period (b the position update's
weight of v^{k+1}: 1/2, the trapezoid; docs/validation.md section 4 derives it)."""
import json, os, re, sys
import numpy as np
sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "../../../../python"))
from cpmflume import load_run
from cpmflume.validation import sloshing_period, sloshing_theory

T0 = sloshing_theory(1.0, 0.5)
w = 2 * np.pi / T0
print("| run | mean dt | period | error | decay per period | scheme: pi w dt b | difference |")
print("|---|---|---|---|---|---|---|")
for d in sys.argv[1:]:
    r = load_run(d)
    s = r.summary
    dt = s["t_end"] / s["steps"]
    m = re.search(r"_b([0-9.]+)", os.path.basename(d))
    b = float(m.group(1)) if m else 0.5
    got = sloshing_period(r, "mode1.amplitude", 0.0)
    scheme = np.pi * w * dt * b
    print("| %s | %.3g | %.4f s | %+.2f%% | %.2f%% | %.2f%% | %+.2f |" % (
        os.path.basename(d.rstrip("/")), dt, got["period"], 100 * (got["period"] - T0) / T0, 100 * got["decay_per_period"],
        100 * scheme, 100 * (scheme - got["decay_per_period"])))
