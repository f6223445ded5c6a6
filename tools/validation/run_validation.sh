#!/usr/bin/env bash
# The full-size validation runs behind docs/validation.md: hydrostatic tank (lattice and +-0.1 l0
# jitter, l0 = 0.02 and 0.01), dam break (l0 = 0.04, 0.02, 0.01) and sloshing (l0 = 0.02, 0.01),
# each on 2 ranks, then the figures in docs/figures and the numbers printed as a table.
# Usage: tools/validation/run_validation.sh [OUT=out/validation]   (about 30 minutes on 2 cores)
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
source "$here/tools/env.sh"
out="${1:-$here/out/validation}"
mkdir -p "$out"
run() { # name case ranks [-set ...]
  local name=$1 case=$2 ranks=$3; shift 3
  echo "== $name: mpirun -n $ranks cpm_petsc -case cases/$case.yaml $*"
  mpirun -n "$ranks" "$here/build/cpm_petsc" -case "$here/cases/$case.yaml" -out "$out/$name" -set output.monitor_every=0 "$@" | tail -1
}
run hydro_l002 hydrostatic 2 -set resolution.l0=0.02
run hydro_l002_jitter hydrostatic 2 -set resolution.l0=0.02 -set resolution.jitter=0.1
run hydro_l001 hydrostatic 2 -set resolution.l0=0.01 -set time.dt=0.002
run hydro_l001_jitter hydrostatic 2 -set resolution.l0=0.01 -set resolution.jitter=0.1 -set time.dt=0.002
run dam_l004 dam_break 2 -set resolution.l0=0.04
run dam_l002 dam_break 2 -set resolution.l0=0.02
run dam_l001 dam_break 2 -set resolution.l0=0.01 -set output.snapshot_interval=0.1
run slosh_l002 sloshing 2 -set resolution.l0=0.02
run slosh_l001 sloshing 2 -set resolution.l0=0.01
/usr/bin/python3 "$here/tools/validation/report.py" "$out" "$here/docs/figures"
