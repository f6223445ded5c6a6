#!/usr/bin/env bash
# One seed of the jittered tank for several variants (two at a time), a snapshot every 0.5 s, then
# track.py: how far the top row's corner particles stand off the walls.
# Usage: bash gaps.sh OUTDIR END SEED "name|options" ...   (BIN=... for another executable)
set -uo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
root="$(cd "$here/../../../.." && pwd)"
source "$root/tools/env.sh"
bin="${BIN:-$root/build/cpm_petsc}"
out=$1; end=$2; seed=$3; shift 3; mkdir -p "$out"
run() {
  local name="${1%%|*}" opts="${1#*|}"
  # shellcheck disable=SC2086
  mpirun -n 1 "$bin" -case "$root/cases/hydrostatic.yaml" -set resolution.l0=0.02 -set resolution.jitter=0.1 -set resolution.seed="$seed" \
    -set time.end="$end" -set output.snapshot_interval=0.5 -set output.timeseries_interval=0.004 -set output.monitor_every=0 $opts \
    -out "$out/$name" < /dev/null > "$out/$name.log" 2>&1
}
args=("$@")
for ((k = 0; k < ${#args[@]}; k += 2)); do
  run "${args[$k]}" &
  if ((k + 1 < ${#args[@]})); then run "${args[$((k + 1))]}" & fi
  wait
done
for v in "$@"; do
  n="${v%%|*}"
  echo "== $n: $(grep -o 'status [a-z_]*' "$out/$n.log")"
  /usr/bin/python3 "$here/track.py" "$out/$n" 1
done
