#!/bin/bash
# Session 32: the validation cases with two builds side by side, double stencils (configured with
# -DCPM_DOUBLE_STENCILS=ON, bitwise the code before) and single (the default).
# Usage: val.sh BIN_DOUBLE BIN_FLOAT OUT     (about 40 minutes on 2 cores)
# Read with: cd python && python3 -m cpmflume hydrostatic OUT/hydro_A | dambreak --a 1 OUT/dam_A ... |
#            sloshing --length 1 --depth 0.5 OUT/slosh_A | seawall --no-snapshots OUT/t2_A OUT/t2_F
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/../../../.." && pwd)"
source "$here/tools/env.sh"
declare -A bin=([A]="$1" [F]="$2")
out="$3"; mkdir -p "$out"; cd "$out"
run() { local b=$1 name=$2 case=$3 ranks=$4; shift 4
  mpirun -n "$ranks" "${bin[$b]}" -case "$here/cases/$case.yaml" -out "${name}_$b" -set output.monitor_every=0 "$@" < /dev/null | tail -1; }
for b in A F; do
  run $b hydro hydrostatic 2 -set resolution.l0=0.02
  run $b hydroj hydrostatic 2 -set resolution.l0=0.02 -set resolution.jitter=0.1
  run $b dam dam_break 2 -set resolution.l0=0.02 -set output.snapshot_interval=0
  run $b dam1 dam_break 1 -set output.snapshot_interval=0
  run $b slosh sloshing 2 -set resolution.l0=0.02 -set output.snapshot_interval=0
  run $b slosh1 sloshing 1 -set output.snapshot_interval=0
  run $b slosh01 sloshing 2 -set resolution.l0=0.01 -set output.snapshot_interval=0
  run $b slosh01r1 sloshing 1 -set resolution.l0=0.01 -set output.snapshot_interval=0
  run $b t2 t2 1 -set resolution.l0=0.02 -set time.end=10 -set output.snapshot_interval=0
  run $b t2r2 t2 2 -set resolution.l0=0.02 -set time.end=10 -set output.snapshot_interval=0
done
