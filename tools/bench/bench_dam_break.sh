#!/usr/bin/env bash
# Throughput benchmark: a dam break of about 50,000 particles (a = 1 m, l0 = 0.0063 m), STEPS steps
# from rest and REPEATS repeats each on 1 and 2 ranks, interleaved so both see the same machine
# load. Prints the median particle-steps/s per core, the time split by phase, PPE iterations and
# memory per particle from each run's summary.json.
# Usage: tools/bench/bench_dam_break.sh [STEPS=60] [REPEATS=3]
set -euo pipefail
# The body is one compound command, read whole before it runs: bash reads a script as it goes,
# so an edit to the file while a long benchmark runs would otherwise break it mid-way.
{
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
source "$here/tools/env.sh"
source "$here/tools/bench/machine.sh"
steps="${1:-60}"; repeats="${2:-3}"
work="$(mktemp -d)"
machine_line
for r in $(seq 1 "$repeats"); do
  for n in 1 2; do
    mpirun -n "$n" "$here/build/cpm_petsc" -case "$here/cases/dam_break.yaml" -out "$work/np${n}_r${r}" \
      -set resolution.l0=0.0063 -set output.snapshot_interval=0 -set output.monitor_every=0 -cpm_max_steps "$steps" > "$work/np${n}_r${r}.log"
  done
done
/usr/bin/python3 - "$work" "$repeats" <<'PY'
import json, statistics, sys
work, repeats = sys.argv[1], int(sys.argv[2])
for n in (1, 2):
    runs = [json.load(open(f"{work}/np{n}_r{r}/summary.json")) for r in range(1, repeats + 1)]
    med = lambda f: statistics.median(f(s) for s in runs)
    s0 = runs[0]
    total = sum(s0["particles"][k] for k in ("fluid", "wall", "dummy"))
    print(f"\n{n} rank(s): {total} particles ({s0['particles']['fluid']} fluid), {s0['steps']} steps, {repeats} runs")
    print(f"  wall time per step (median)         {med(lambda s: s['wall_time_s'] / s['steps']):.3f} s")
    print(f"  particle-steps/s per core (median)  {med(lambda s: s['particle_steps_per_s_per_core']):.0f}")
    print(f"  PPE iterations mean / max           {med(lambda s: s['ppe']['mean_iterations']):.1f} / {med(lambda s: s['ppe']['max_iterations']):.0f}")
    print(f"  memory per particle (peak RSS sum)  {med(lambda s: s['memory_bytes_per_particle']):.0f} B")
    print("  phases (median s over the run, max over ranks):")
    for k in s0["phases_s"]:
        print(f"    {k:16s} {med(lambda s: s['phases_s'][k]):8.3f}")
PY
rm -rf "$work"
exit
}
