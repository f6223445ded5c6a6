#!/usr/bin/env bash
# The jittered tank at l0 = 0.02 to 3 s, 1 rank, for jitter seeds 1..N: the method, the blend
# everywhere and the surface-only blend (c = -1), two runs at a time; then excess.py over them.
# Usage: bash run.sh OUTDIR [N [END]]   (N seeds, default 10; END s, default 3; about 6 s a run for 3 s)
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
root="$(cd "$here/../../../.." && pwd)"
source "$root/tools/env.sh"
out="$1"; n="${2:-10}"; end="${3:-3}"
mkdir -p "$out"
declare -A variant=([method]="" [all]="-cpm_study_exact_projection -1" [surface]="-cpm_study_exact_projection -1 -cpm_study_exact_projection_region surface")
jobs=()
for s in $(seq 1 "$n"); do
  for v in method all surface; do
    jobs+=("$v $s")
  done
done
run() {
  local v="$1" s="$2"
  # shellcheck disable=SC2086  # the variant's options split into words
  mpirun -n 1 "$root/build/cpm_petsc" -case "$root/cases/hydrostatic.yaml" -set resolution.l0=0.02 -set resolution.jitter=0.1 \
    -set resolution.seed="$s" -set time.end="$end" -set output.snapshot_interval="$end" -set output.timeseries_interval=0.004 \
    -set output.monitor_every=0 ${variant[$v]} -out "$out/${v}_s$s" > "$out/${v}_s$s.log" 2>&1 < /dev/null
}
for ((k = 0; k < ${#jobs[@]}; k += 2)); do
  run ${jobs[$k]} &
  if ((k + 1 < ${#jobs[@]})); then run ${jobs[$((k + 1))]} & fi
  wait
done
for v in method all surface; do
  /usr/bin/python3 "$root/docs/data/accuracy/jitter_s28/excess.py" "$out"/${v}_s*/
done
/usr/bin/python3 "$here/windows.py" "0.2,1,2,3$( ((end > 3)) && seq -s, 4 2 "$end" | sed 's/^/,/')" $(ls -d "$out"/*_s*/ | sort -V)
