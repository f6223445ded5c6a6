#!/bin/bash
# Session 33: the validation cases with the PPE operator assembled (-ppe_operator assembled,
# bitwise the code before) and applied through the stencils (the default), one build.
# Usage: val.sh BIN OUT     (about 25 minutes on 2 cores)
# Read with: cd python && python3 -m cpmflume dambreak --a 1 OUT/dam_A ... |
#            sloshing --length 1 --depth 0.5 OUT/slosh_A | seawall --no-snapshots OUT/t2r2_A OUT/t2r2_S
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/../../../.." && pwd)"
source "$here/tools/env.sh"
bin="$1"; out="$2"; mkdir -p "$out"; cd "$out"
declare -A op=([A]=assembled [S]=stencils)
run() { local v=$1 name=$2 case=$3 ranks=$4; shift 4
  mpirun -n "$ranks" "$bin" -case "$here/cases/$case.yaml" -out "${name}_$v" -set output.monitor_every=0 -ppe_operator "${op[$v]}" "$@" < /dev/null | tail -1; }
for v in A S; do
  run $v dam dam_break 2 -set resolution.l0=0.02 -set output.snapshot_interval=0
  run $v dam1 dam_break 1 -set resolution.l0=0.02 -set output.snapshot_interval=0
  run $v slosh sloshing 2 -set resolution.l0=0.02 -set output.snapshot_interval=0
  run $v t2r2 t2 2 -set resolution.l0=0.02 -set time.end=10 -set output.snapshot_interval=0
done
