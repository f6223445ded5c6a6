#!/usr/bin/env bash
# The jittered tank (l0 = 0.02, +-0.1 l0, 1 rank) for several seeds and variants, two runs at a time,
# then quarters.py over the runs.
# Usage: bash run.sh OUTDIR END "SEEDS" "name|options" ...   (BIN=... for another executable)
# e.g.   bash run.sh out 11.3 "1 2 3 4 5" "method|" "hv3|-set numerics.hyperviscosity=3e-3"
set -uo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
root="$(cd "$here/../../../.." && pwd)"
source "$root/tools/env.sh"
bin="${BIN:-$root/build/cpm_petsc}"
out="$1"; end="$2"; seeds="$3"; shift 3
mkdir -p "$out"
jobs=()
for v in "$@"; do for s in $seeds; do jobs+=("$v#$s"); done; done
run() {
  local spec="$1" name opts s
  name="${spec%%|*}"; opts="${spec#*|}"; s="${opts##*#}"; opts="${opts%#*}"
  # shellcheck disable=SC2086  # the variant's options split into words
  mpirun -n 1 "$bin" -case "$root/cases/hydrostatic.yaml" -set resolution.l0=0.02 -set resolution.jitter=0.1 \
    -set resolution.seed="$s" -set time.end="$end" -set output.snapshot_interval="$end" -set output.timeseries_interval=0.004 \
    -set output.monitor_every=0 $opts -out "$out/${name}_s$s" > "$out/${name}_s$s.log" 2>&1 < /dev/null
}
for ((k = 0; k < ${#jobs[@]}; k += 2)); do
  run "${jobs[$k]}" &
  if ((k + 1 < ${#jobs[@]})); then run "${jobs[$((k + 1))]}" & fi
  wait
done
/usr/bin/python3 "$here/quarters.py" $(ls -d "$out"/*_s*/ | sort -V)
