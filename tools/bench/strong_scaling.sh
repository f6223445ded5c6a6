#!/usr/bin/env bash
# Strong scaling 1 -> 2 ranks, interleaved pair by pair (this machine is shared: a single pair can
# read 0.63 or 0.95). Prints each pair's wall times and efficiency, the medians, the efficiency on
# the medians, and the per-core throughput against the CPM paper's (87,841 particles at 2.7 s a
# step on 2 cores: 16,267 particle-steps/s per core).
# Usage: tools/bench/strong_scaling.sh STEPS REPEATS CPM_PETSC_ARGS...
#   e.g. tools/bench/strong_scaling.sh 40 7 -restart T2_L0005/checkpoint.h5   (T2_L0005: performance.md session 29)
# STEPS is passed as -cpm_max_steps, the last step's number: from a checkpoint written at step k
# the runs do STEPS - k steps (39 from T2_L0005, written at step 1). The throughput is
# summary.json's, over the steps run.
set -euo pipefail
{
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
source "$here/tools/env.sh"
source "$here/tools/bench/machine.sh"
steps="$1"; repeats="$2"; shift 2
bin="${BIN:-$here/build/cpm_petsc}"
work="$(mktemp -d)"
machine_line
echo "runs in $work (left there if one fails)"
echo "$bin $*, $steps steps, $repeats pairs"
for r in $(seq 1 "$repeats"); do
  for n in 1 2; do
    mpirun -n "$n" "$bin" "$@" -out "$work/np${n}_$r" -set output.snapshot_interval=0 -set output.monitor_every=0 \
      -cpm_max_steps "$steps" > "$work/np${n}_$r.log" 2>&1 < /dev/null
  done
done
/usr/bin/python3 - "$work" "$repeats" <<'PY'
import json, statistics, sys
work, repeats = sys.argv[1], int(sys.argv[2])
runs = {n: [json.load(open(f"{work}/np{n}_{r}/summary.json")) for r in range(1, repeats + 1)] for n in (1, 2)}
w = {n: [s["wall_time_s"] for s in runs[n]] for n in (1, 2)}
for r in range(repeats):
    print(f"pair {r + 1}: 1 rank {w[1][r]:.2f} s, 2 ranks {w[2][r]:.2f} s, efficiency {w[1][r] / (2 * w[2][r]):.2f}")
m1, m2 = statistics.median(w[1]), statistics.median(w[2])
pairs = [a / (2 * b) for a, b in zip(w[1], w[2])]
print(f"medians: 1 rank {m1:.2f} s, 2 ranks {m2:.2f} s; efficiency on the medians {m1 / (2 * m2):.3f}, median of the pairs {statistics.median(pairs):.3f}")
paper = 87841 / 2.7 / 2
for n in (1, 2):
    per_core = [s["particle_steps_per_s"] / n for s in runs[n]]
    med, best = statistics.median(per_core), max(per_core)
    print(f"{n} rank(s): {med:,.0f} particle-steps/s per core on the median ({med / paper:.1f}x the paper's), {best:,.0f} at best ({best / paper:.1f}x)")
PY
rm -rf "$work"
exit
}
