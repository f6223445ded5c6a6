"""The largest kinetic energy in the first and the second half of each run (the jittered tank's
criterion compares them). Usage: PYTHONPATH=python /usr/bin/python3 docs/data/accuracy/projection_s23/ke_maxima.py RUN..."""
import sys

from cpmflume import load_run

for d in sys.argv[1:]:
    ke = load_run(d).series["energy.ke"]
    n = len(ke)
    print(d.rstrip("/").split("/")[-1].ljust(40), f"KE max 1st half {ke[:n // 2].max():.4f} 2nd half {ke[n // 2:].max():.4f} J/m")
