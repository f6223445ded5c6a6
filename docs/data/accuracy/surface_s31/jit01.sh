#!/usr/bin/env bash
# The jittered tank at l0 = 0.01 (+-0.1 l0, 1 rank, 11.3 s): the method and d = l0/2 side by side
# for each seed, into ./jit01 (then quarters.py of ../jitter_s30 over jit01/*_s*/).
# Usage: bash jit01.sh "SEEDS"   (BIN=... for another executable); results.txt used "1" then "2 3 4 5"
set -uo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/../../../.." && pwd)"
source "$root/tools/env.sh"
bin="${BIN:-$root/build/cpm_petsc}"
mkdir -p jit01
for s in $1; do
  for v in "method|" "r05|-set numerics.surface_distance_ratio=0.5"; do
    n=${v%%|*}; o=${v#*|}
    # shellcheck disable=SC2086  # the variant's options split into words
    mpirun -n 1 "$bin" -case "$root/cases/hydrostatic.yaml" -set resolution.l0=0.01 -set resolution.jitter=0.1 -set resolution.seed="$s" \
      -set time.end=11.3 -set output.snapshot_interval=11.3 -set output.timeseries_interval=0.004 -set output.monitor_every=0 $o \
      -out "jit01/${n}_s$s" > "jit01_${n}_$s.log" 2>&1 < /dev/null &
  done
  wait
done
