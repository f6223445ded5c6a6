#!/usr/bin/env bash
# The main job on its default, small settings: install and build if needed, run the dam break on
# 2 ranks, print the headline results and write a plot (out/demo/dam_break.png).
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
"$here/tools/setup.sh"
source "$here/tools/env.sh"
out="${1:-$here/out/demo}"
rm -rf "$out"
mpirun -n 2 "$here/build/cpm_petsc" -case "$here/cases/dam_break.yaml" -out "$out" -set resolution.l0=0.03 -set output.monitor_every=50
cd "$here"
/usr/bin/python3 -m cpmflume summary "$out"
/usr/bin/python3 -m cpmflume dambreak "$out" --a 1.0 --out "$out/dam_break.png"
/usr/bin/python3 -m cpmflume snapshot "$out" --index -1 --field pressure --out "$out/final_pressure.png"
echo "plots: $out/dam_break.png $out/final_pressure.png"
