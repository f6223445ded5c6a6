#!/bin/bash
# tank.sh OUT RANKS [extra options], from the repository root: the suite's jittered hydrostatic tank
# (CPM_EXE: the binary, build/cpm_petsc by default), and its kinetic energy's halves and quarters
source "$(cd "$(dirname "$0")/../../../.." && pwd)/tools/env.sh"
out=$1; n=$2; shift 2
mpirun -n $n ${CPM_EXE:-build/cpm_petsc} -case cases/hydrostatic.yaml -out $out -set resolution.l0=0.02 -set resolution.jitter=0.1 -set time.end=11.288 -set output.snapshot_interval=0.25 -set output.timeseries_interval=0.05 -set output.monitor_every=0 "$@" < /dev/null > $out.log 2>&1
/usr/bin/python3 - $out <<'PY'
import sys, csv, numpy as np
r=list(csv.DictReader(open(sys.argv[1]+'/timeseries.csv')))
ke=np.array([float(x['energy.ke']) for x in r]); n=len(ke)
print(sys.argv[1], 'first-half max %.4f second-half max %.4f ratio %.2f; quarter means %.4f %.4f' % (ke[:n//2].max(), ke[n//2:].max(), ke[n//2:].max()/ke[:n//2].max(), ke[:n//4].mean(), ke[-(n//4):].mean()))
PY
