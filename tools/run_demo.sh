#!/usr/bin/env bash
# The main job on its default, small settings: install and build if needed, run the T2 seawall
# case (Hsiao & Lin 2010 / CPM paper) at the coarse setting l0 = 0.02 on 2 ranks (a few minutes),
# print the overtopping volume, peak pressures and peak forces, and write plots to out/demo/.
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
"$here/tools/setup.sh"
source "$here/tools/env.sh"
out="${1:-$here/out/demo}"
rm -rf "$out"
mpirun -n 2 "$here/build/cpm_petsc" -case "$here/cases/t2.yaml" -out "$out" \
  -set resolution.l0=0.02 -set time.dt=2e-3 -set output.snapshot_interval=0.2 -set output.monitor_every=500
cd "$here"
/usr/bin/python3 -m cpmflume seawall "$out" --out "$out/plots"
echo "plots: $out/plots/{gauges,pressures,forces,overtopping}.png and snapshot_{breaker,impact,lee_jet}.png"
