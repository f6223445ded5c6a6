"""The particle-scale part of gauge records: the rms deviation of a gauge's eta from its 0.2 s
running mean, in 1 s windows of lab time (mm). Used for docs/performance.md session 20.
Usage: PYTHONPATH=python /usr/bin/python3 docs/data/performance/s20/particle_noise.py GAUGE RUN [RUN ...]"""
import sys

import numpy as np

from cpmflume.run import load_run
from cpmflume.seawall import lab_time

gauge, runs = sys.argv[1], sys.argv[2:]
edges = np.arange(-4, 12.01, 1.0)
print(f"{gauge}, t_lab from " + " ".join(f"{a:6.0f}" for a in edges[:-1]))
for path in runs:
    run = load_run(path)
    t, eta = lab_time(run), run.series[gauge + ".eta"]
    w = max(1, int(round(0.2 / np.median(np.diff(t)))))
    dev = eta - np.convolve(eta, np.ones(w) / w, mode="same")
    inner = np.zeros(len(t), bool)
    inner[w:-w] = True  # the running mean is cut at the record's ends
    rms = [1000 * np.sqrt(np.mean(dev[inner & (t >= a) & (t < b)] ** 2)) for a, b in zip(edges[:-1], edges[1:])]
    print(f"{path.rstrip('/').split('/')[-1]:22s}" + " ".join(f"{v:6.2f}" for v in rms))
