"""Time-mean pressure less rho g (h - y) (h: the free-surface particles' mean height) over 0.5-3 s, for the
left wall's particles and the first fluid column, by height.
Usage: /usr/bin/python3 wallp.py RUN..."""
import os
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "../../../../python"))
from cpmflume import load_run
import numpy as np
for d in sys.argv[1:]:
    r = load_run(d); acc = {}
    for i in range(0, len(r.snapshot_files()), 5):
        s = r.snapshot(i); tt = float(s.time)
        if tt < 0.5 or tt > 3.0: continue
        f = s.kind == 0
        h = s.position[f & (s.free_surface > 0), 1].mean()
        for name, m in [('wall', (s.kind == 1) & (abs(s.position[:, 0]) < 1e-6)), ('fluid col1', f & (s.position[:, 0] < 0.03))]:
            for yy in [0.5, 0.48, 0.46, 0.44, 0.40]:
                k = m & (abs(s.position[:, 1] - yy) < 0.01)
                if k.any():
                    acc.setdefault((name, yy), []).append((s.pressure[k] - 1000 * 9.81 * (h - s.position[k, 1])).mean())
    print(d, ' '.join(f'{n}@{y}: {np.mean(v):+.1f}' for (n, y), v in sorted(acc.items())))
