#!/usr/bin/env bash
# The dam break (l0 given, 1 rank, to T = 2.6) for several variants: the lead over Martin & Moyce and
# summary.json's negative_pressure (what numerics.clamp_negative_pressure removes).
# Usage: bash clamp.sh OUTDIR L0 "name|options" ...   (BIN=... for another executable)
set -uo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
root="$(cd "$here/../../../.." && pwd)"
source "$root/tools/env.sh"
bin="${BIN:-$root/build/cpm_petsc}"
out=$1; l0=$2; shift 2; mkdir -p "$out"
for v in "$@"; do
  n="${v%%|*}"; o="${v#*|}"
  # shellcheck disable=SC2086
  mpirun -n 1 "$bin" -case "$root/cases/dam_break.yaml" -set resolution.l0="$l0" -set time.end=0.5868 -set output.snapshot_interval=0 \
    $o -out "$out/$n" < /dev/null > "$out/$n.log" 2>&1
  /usr/bin/python3 - "$out/$n" "$root/python" <<'PY'
import json, os, sys
sys.path.insert(0, sys.argv[2])
from cpmflume import load_run
from cpmflume.validation import dam_break_front
r = load_run(sys.argv[1]); s = r.summary; neg = s["negative_pressure"]
lead = " ".join(f"{v * 100:+.1f}%" for v in dam_break_front(r, 1.0).values())
print(f"| {os.path.basename(sys.argv[1])} | {s['steps']} | {neg['fluid_particle_steps'] / s['steps']:.1f} | {neg['wall_particle_steps'] / s['steps']:.1f} | "
      f"{neg['most_negative_pa']:.0f} Pa at {neg['most_negative_t']:.3f} s | {lead} | {s['status']} |")
PY
done
