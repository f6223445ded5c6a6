"""How far the top row's corner particles (the fluid nearest (0.02, 0.5) and (0.98, 0.5) at t = 0)
stand off the walls, snapshot by snapshot.
Usage: /usr/bin/python3 track.py RUN [EVERY]"""
import os
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "../../../../python"))
from cpmflume import load_run
import numpy as np
r = load_run(sys.argv[1]); step = int(sys.argv[2]) if len(sys.argv) > 2 else 1
s = r.snapshot(0); f = s.kind == 0
ids = []
for c in ([0.02, 0.5], [0.98, 0.5]):
    d = np.hypot(*(s.position - np.array(c)).T); d[~f] = 9; ids.append(s.gid[np.argmin(d)])
t, ke = r.series['t'], r.series['energy.ke']
for i in range(0, len(r.snapshot_files()), step):
    s = r.snapshot(i); gl = list(s.gid); tt = float(s.time)
    L = s.position[gl.index(ids[0])]; R = s.position[gl.index(ids[1])]
    k = ke[np.argmin(abs(t - tt))]
    print(f"{tt:5.2f} KE {k:.1e} left corner gap {L[0]/0.02:.2f} l0 (y {L[1]:.3f})  right corner gap {(1-R[0])/0.02:.2f} l0 (y {R[1]:.3f})")
