"""The fastest fluid particle of each snapshot between two times, with KE and the smallest fluid pressure.
Usage: /usr/bin/python3 burst.py RUN T0 T1"""
import os
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "../../../../python"))
from cpmflume import load_run
import numpy as np
r=load_run(sys.argv[1]); a,b=float(sys.argv[2]),float(sys.argv[3])
for i in range(len(r.snapshot_files())):
    s=r.snapshot(i); tt=float(s.time)
    if tt<a or tt>b: continue
    f=s.kind==0; sp=np.sqrt((s.velocity**2).sum(1)); sp[~f]=0; k=np.argmax(sp)
    ke=0.5*1000*0.02**2*(sp[f]**2).sum()
    print(f'{tt:.3f} KE {ke:.2e} vmax {sp[k]:.3f} gid {s.gid[k]} at ({s.position[k,0]:.3f},{s.position[k,1]:.3f}) fs {s.free_surface[k]} p {s.pressure[k]:.0f} pmin {s.pressure[f].min():.0f}')
