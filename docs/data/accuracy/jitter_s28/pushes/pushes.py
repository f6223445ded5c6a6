"""Where a run's wall pushes come from (docs/validation.md section 5): the PUSH lines of
-cpm_push_log grouped by wall segment (count, distinct particles, free-surface ones, time span,
depth in the l0/2 band, approach speed) and by second.
Usage: python3 pushes.py FILE... (a run's stdout, or the .push files here)"""
import sys, collections
def load(f):
    rows=[]
    for line in open(f):
        if not line.startswith('PUSH'): continue
        t=line.split()
        d=dict(zip(t[1::2],t[2::2]))
        rows.append(d)
    return rows
for f in sys.argv[1:]:
    R=load(f)
    print('==',f,len(R),'pushes')
    seg=collections.Counter(r['segment'] for r in R)
    for s,n in seg.most_common(8):
        rr=[r for r in R if r['segment']==s]
        ts=sorted(float(r['t']) for r in rr)
        dep=sorted(float(r['depth_l0']) for r in rr)
        vn=sorted(float(r['vn']) for r in rr)
        surf=sum(int(r['surface']) for r in rr)
        ids=len(set(r['gid'] for r in rr))
        print(f'  {s:34s} n={n:4d} ids={ids:3d} surf={surf:3d} t {ts[0]:.2f}-{ts[-1]:.2f} (median {ts[len(ts)//2]:.2f}) depth med {dep[len(dep)//2]:.4f} max {dep[-1]:.4f}  vn med {vn[len(vn)//2]:+.4f} min {vn[0]:+.4f}')
    # time histogram
    h=collections.Counter(int(float(r['t'])) for r in R)
    print('  per second:', ' '.join(f'{k}:{h[k]}' for k in sorted(h)))
