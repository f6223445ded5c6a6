#!/usr/bin/env bash
# Screens PETSc/cpm option sets on one build: every variant runs STEPS steps from the same start
# (a case from rest, or a checkpoint, so that a mid-run state can be timed), REPEATS times,
# interleaved variant by variant so that all see the same machine load. Prints the medians of the
# wall time per step, particle-steps/s per core, PCSetUp, KSPSolve (PETSc logs PCSetUp outside it) and the
# PPE iterations of the timed steps (the time series is written every step for that), and each
# variant's wall time relative to the first; then every phase's median time (summary.json
# phases_s, over the timed steps), variant by variant.
# Usage: tools/bench/options_screen.sh RANKS STEPS REPEATS START VARIANTS_FILE
#   START: a case file (cases/t2.yaml) or a checkpoint (.../checkpoint.h5; its run directory must
#          hold the run's timeseries.csv, as a restart reads it)
#   VARIANTS_FILE: one variant a line, "name | options" ('#' starts a comment); the first is the
#          reference. Options that begin with @PATH run the build at PATH instead of CPM_EXE, so
#          builds can be compared from a mid-run state too ("old | @/path/cpm_petsc_old").
#          Extra cpm_petsc arguments for every variant: CPM_ARGS="-set resolution.l0=0.005".
set -euo pipefail
# The body is one compound command, read whole before it runs: bash reads a script as it goes,
# so an edit to the file while a long benchmark runs would otherwise break it mid-way.
{
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
source "$here/tools/env.sh"
source "$here/tools/bench/machine.sh"
ranks="$1"; steps="$2"; repeats="$3"; start="$4"; vfile="$5"
exe="${CPM_EXE:-$here/build/cpm_petsc}"
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
mapfile -t variants < <(grep -v '^\s*#' "$vfile" | grep -v '^\s*$')
if [[ "$start" == *.h5 ]]; then
  step0=$(/usr/bin/python3 -c "import h5py; print(int(h5py.File('$start', 'r')['state'].attrs['step']))")
  from=(-restart "$start")
else
  step0=0
  from=(-case "$start")
fi
machine_line
echo "build: $exe ($(git -C "$here" rev-parse --short HEAD)) unless a variant names its own; start: $start (step $step0); $ranks rank(s), $steps steps, $repeats repeats; CPM_ARGS: ${CPM_ARGS:-}"
for r in $(seq 1 "$repeats"); do
  for k in "${!variants[@]}"; do
    opts="${variants[$k]#*|}"
    bin="$exe"
    read -r first rest <<< "$opts" || true
    if [[ "${first:-}" == @* ]]; then bin="${first#@}"; opts="${rest:-}"; fi
    # shellcheck disable=SC2086  # the option strings are meant to split into words
    mpirun -n "$ranks" "$bin" "${from[@]}" -out "$work/v${k}_$r" -set output.snapshot_interval=0 -set output.monitor_every=0 \
      -set output.timeseries_interval=0 -cpm_max_steps $((step0 + steps)) ${CPM_ARGS:-} $opts > "$work/v${k}_$r.log" 2>&1 < /dev/null || true
  done
done
/usr/bin/python3 - "$work" "$repeats" "$step0" "${variants[@]}" <<'PY'
import csv, json, os, statistics, sys
work, repeats, step0 = sys.argv[1], int(sys.argv[2]), int(sys.argv[3])
names = [v.split("|")[0].strip() for v in sys.argv[4:]]
print(f"\n{'variant':44s} {'s/step':>8s} {'p-steps/s/core':>15s} {'PCSetUp':>8s} {'KSPSolve':>9s} {'its':>5s} {'wall/ref':>8s}")
ref, phases = None, {}
for k, name in enumerate(names):
    rows, failed = [], []
    for r in range(1, repeats + 1):
        f = f"{work}/v{k}_{r}/summary.json"
        s = json.load(open(f)) if os.path.exists(f) else {"status": "no summary.json"}
        if s.get("status") != "completed":
            failed.append(s.get("failure", s.get("status")))
            continue
        with open(f"{work}/v{k}_{r}/timeseries.csv") as fh:
            its = [float(x["ppe_iterations"]) for x in csv.DictReader(fh) if int(x["step"]) > step0]
        steps = s["steps"] - step0
        rows.append((s["wall_time_s"] / steps, s["particle_steps_per_s_per_core"], s["phases_s"]["ppe_pc_setup"],
                     s["phases_s"]["ppe_ksp_solve"], sum(its) / len(its)))
        phases.setdefault(name, []).append(s["phases_s"])
    if not rows:
        print(f"{name:44s} failed: {str(failed[0])[:120]}")
        continue
    m = [statistics.median(c) for c in zip(*rows)]
    ref = ref or m[0]
    print(f"{name:44s} {m[0]:8.4f} {m[1]:15,.0f} {m[2]:8.3f} {m[3]:9.3f} {m[4]:5.1f} {m[0] / ref:8.3f}"
          + (f"  ({len(failed)} failed)" if failed else ""))
# every phase of -log_view's events, median over the repeats, seconds over the timed steps
if phases:
    keys = list(next(iter(phases.values()))[0])
    print(f"\n{'phase (s, median)':20s}" + "".join(f" {n[:12]:>12s}" for n in phases))
    for key in keys:
        print(f"{key:20s}" + "".join(f" {statistics.median(p[key] for p in phases[n]):12.3f}" for n in phases))
PY
exit
}
