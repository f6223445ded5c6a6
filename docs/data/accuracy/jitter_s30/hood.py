"""The particles around one particle (by gid) at the given snapshot times: position, surface flag, pressure, velocity.
Usage: /usr/bin/python3 hood.py RUN GID T1,T2,... [RADIUS]"""
import os
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "../../../../python"))
from cpmflume import load_run
import numpy as np
r=load_run(sys.argv[1]); g0=int(sys.argv[2]); times=[float(x) for x in sys.argv[3].split(',')]; rad=float(sys.argv[4]) if len(sys.argv)>4 else 0.045
for i in range(len(r.snapshot_files())):
    s=r.snapshot(i); tt=float(s.time)
    if not any(abs(tt-x)<1e-6 for x in times): continue
    g=list(s.gid).index(g0); c=s.position[g]
    d=np.hypot(*(s.position-c).T); m=(d<rad)&(s.position[:,1]>c[1]-0.025)
    print(f'--- t={tt:.3f}')
    for j in np.where(m)[0][np.argsort(-s.position[m,1]*100+s.position[m,0])]:
        print(f'  gid {s.gid[j]:5d} k{s.kind[j]} ({s.position[j,0]:.4f},{s.position[j,1]:.4f}) fs {s.free_surface[j]} p {s.pressure[j]:6.0f} v ({s.velocity[j,0]:+.3f},{s.velocity[j,1]:+.3f})')
