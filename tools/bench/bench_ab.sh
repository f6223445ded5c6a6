#!/usr/bin/env bash
# Before/after benchmark of two builds on the same case, interleaved run by run so both see the
# same machine load (this machine is shared). Prints the medians of wall time per step, of
# particle-steps/s per core and of each -log_view phase, and the ratio B / A.
# Usage: tools/bench/bench_ab.sh BIN_A BIN_B [RANKS=1] [STEPS=30] [REPEATS=5] [-- extra cpm_petsc args]
# Default case: the 50,000-particle dam break of bench_dam_break.sh. To compare options on one
# build, pass the same binary twice with A_ARGS / B_ARGS, e.g.
#   B_ARGS="-ppe_ksp_rtol 1e-4" tools/bench/bench_ab.sh build/cpm_petsc build/cpm_petsc 2 60 3
set -euo pipefail
# The body is one compound command, read whole before it runs: bash reads a script as it goes,
# so an edit to the file while a long benchmark runs would otherwise break it mid-way.
{
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
source "$here/tools/env.sh"
source "$here/tools/bench/machine.sh"
a="$1"; b="$2"; ranks="${3:-1}"; steps="${4:-30}"; repeats="${5:-5}"
shift $(( $# < 5 ? $# : 5 )); [ "${1:-}" = "--" ] && shift
extra=("$@")
[ ${#extra[@]} -eq 0 ] && extra=(-case "$here/cases/dam_break.yaml" -set resolution.l0=0.0063)
work="$(mktemp -d)"
machine_line
echo "A = $a ${A_ARGS:-}"; echo "B = $b ${B_ARGS:-}"; echo "$ranks rank(s), $steps steps, $repeats repeats, args: ${extra[*]}"
for r in $(seq 1 "$repeats"); do
  for v in A B; do
    bin="$a"; opts="${A_ARGS:-}"; [ "$v" = B ] && { bin="$b"; opts="${B_ARGS:-}"; }
    # shellcheck disable=SC2086  # the options are meant to split into words
    mpirun -n "$ranks" "$bin" "${extra[@]}" $opts -out "$work/${v}_$r" -set output.snapshot_interval=0 -set output.monitor_every=0 \
      -cpm_max_steps "$steps" > "$work/${v}_$r.log" 2>&1 < /dev/null
  done
done
/usr/bin/python3 - "$work" "$repeats" <<'PY'
import json, statistics, sys
work, repeats = sys.argv[1], int(sys.argv[2])
runs = {v: [json.load(open(f"{work}/{v}_{r}/summary.json")) for r in range(1, repeats + 1)] for v in "AB"}
med = lambda v, f: statistics.median(f(s) for s in runs[v])
rows = [("wall time per step (s)", lambda s: s["wall_time_s"] / s["steps"]),
        ("particle-steps/s per core", lambda s: s["particle_steps_per_s_per_core"]),
        ("PPE iterations (mean)", lambda s: s["ppe"]["mean_iterations"])]
rows += [(f"phase {k} (s)", (lambda k: lambda s: s["phases_s"][k])(k)) for k in runs["A"][0]["phases_s"]]
print(f"{'median over ' + str(repeats) + ' runs':40s} {'A':>12s} {'B':>12s} {'B/A':>7s}")
for name, f in rows:
    x, y = med("A", f), med("B", f)
    print(f"{name:40s} {x:12.4g} {y:12.4g} {y / x if x else float('nan'):7.3f}")
PY
rm -rf "$work"
exit
}
