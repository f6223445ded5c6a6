#!/usr/bin/env bash
# Whole runs of two variants of one case, started together so that both see the same machine load
# for as long as both run, each on RANKS ranks (1 on this 2-core machine). A short benchmark
# (bench_ab.sh, options_screen.sh) times a few steps; this answers whether a cheaper setting
# keeps a run's outcomes: it prints each run's wall time per step and PPE iterations, the ratio
# B / A, and the outcome table of `cpmflume seawall` (for a seawall case) or `cpmflume summary`.
# The run that ends first leaves the other alone on the machine: compare the time per step of the
# common stretch in the logs (output.monitor_every) when the two differ much in length.
# Usage: tools/bench/side_by_side.sh OUT RANKS "A options" "B options" [-- cpm_petsc args]
#   e.g. tools/bench/side_by_side.sh /tmp/radius 1 "" "-set numerics.support_ratio=2.6" \
#          -- -case cases/t2.yaml -set resolution.l0=0.01 -set time.dt=1e-3
# The run directories stay in OUT/A and OUT/B (a stopped pair continues with -restart).
set -euo pipefail
# The body is one compound command, read whole before it runs: bash reads a script as it goes,
# so an edit to the file while a long benchmark runs would otherwise break it mid-way.
{
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
source "$here/tools/env.sh"
source "$here/tools/bench/machine.sh"
out="$1"; ranks="$2"; a_opts="$3"; b_opts="$4"
shift 4; [ "${1:-}" = "--" ] && shift
extra=("$@")
exe="${CPM_EXE:-$here/build/cpm_petsc}"
mkdir -p "$out"
machine_line
echo "build: $exe ($(git -C "$here" rev-parse --short HEAD)); $ranks rank(s) each; args: ${extra[*]}"
echo "A: $a_opts"; echo "B: $b_opts"
pids=()
for v in A B; do
  opts="$a_opts"; [ "$v" = B ] && opts="$b_opts"
  # shellcheck disable=SC2086  # the option strings are meant to split into words
  mpirun -n "$ranks" "$exe" "${extra[@]}" $opts -out "$out/$v" -set output.snapshot_interval=0 \
    > "$out/$v.log" 2>&1 < /dev/null &
  pids+=($!)
done
status=0
for p in "${pids[@]}"; do wait "$p" || status=1; done
[ $status -eq 0 ] || echo "a run failed: see $out/A.log and $out/B.log"
for v in A B; do
  [ -f "$out/$v/summary.json" ] || { echo "no $out/$v/summary.json: the run stopped before it wrote one"; exit 1; }
done
/usr/bin/python3 - "$out" <<'PY'
import json, sys
out = sys.argv[1]
runs = {v: json.load(open(f"{out}/{v}/summary.json")) for v in "AB"}
print(f"\n{'':28s} {'A':>12s} {'B':>12s} {'B/A':>7s}")
rows = [("status", lambda s: s["status"]), ("steps", lambda s: s["steps"]), ("t_end [s]", lambda s: s["t_end"]),
        ("wall time per step [s]", lambda s: s["wall_time_total_s"] / max(s["steps"], 1)),
        ("PPE iterations (mean)", lambda s: s["ppe"]["mean_iterations"])]
fmt = lambda x: f"{x:.4g}" if isinstance(x, float) else str(x)
for name, f in rows:
    x, y = f(runs["A"]), f(runs["B"])
    ratio = f"{y / x:7.3f}" if isinstance(x, float) and x else ""
    print(f"{name:28s} {fmt(x):>12s} {fmt(y):>12s} {ratio}")
PY
kind=summary
grep -q "type: overtopping" "$out/A/resolved_case.yaml" && kind="seawall --no-snapshots --out $out/plots --labels A,B"
# shellcheck disable=SC2086  # $kind is a subcommand with its options
/usr/bin/python3 -m cpmflume $kind "$out/A" "$out/B"
exit $status
}
