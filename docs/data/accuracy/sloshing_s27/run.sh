#!/bin/bash
# Session 27: the sloshing tank's first-mode amplitude (probe mode1, surface_mode) against the
# time step, the position update's weight and shifting; 1 rank, 7.2 s (six periods).
# Usage: bash run.sh OUTDIR [L0]   (two runs at a time)
set -u
out=${1:?outdir}; l0=${2:-0.01}
here=$(cd "$(dirname "$0")" && pwd); root=$(cd "$here/../../../.." && pwd)
B=$root/build/cpm_petsc; C=$root/cases/sloshing.yaml
common="-set resolution.l0=$l0 -set time.end=7.2 -set output.snapshot_interval=0 -set output.timeseries_interval=0.005"
run() { name=$1; shift; [ -f "$out/$name/summary.json" ] || $B -case $C $common -out "$out/$name" "$@" > "$out/$name.log" 2>&1 < /dev/null; }
mkdir -p "$out"
jobs=(
  "dt8e-3 -set time.dt=8e-3"
  "dt4e-3 -set time.dt=4e-3"
  "dt2e-3 -set time.dt=2e-3"
  "dt1e-3 -set time.dt=1e-3"
  "dt2e-3_reg4e-3 -set time.dt=2e-3 -set numerics.regularisation_dt=4e-3"
  "dt1e-3_reg4e-3 -set time.dt=1e-3 -set numerics.regularisation_dt=4e-3"
  "dt4e-3_noshift -set time.dt=4e-3 -set numerics.shifting.enabled=false"
  "dt2e-3_noshift -set time.dt=2e-3 -set numerics.shifting.enabled=false"
  "dt1e-3_noshift -set time.dt=1e-3 -set numerics.shifting.enabled=false"
  "dt4e-3_b0.25 -set time.dt=4e-3 -cpm_study_position_weight 0.25"
  "dt4e-3_b0.25_noshift -set time.dt=4e-3 -cpm_study_position_weight 0.25 -set numerics.shifting.enabled=false"
  "dt4e-3_cm1 -set time.dt=4e-3 -cpm_study_exact_projection -1"
  "dt4e-3_cm1_noshift -set time.dt=4e-3 -cpm_study_exact_projection -1 -set numerics.shifting.enabled=false"
  "dt2e-3_cm1 -set time.dt=2e-3 -cpm_study_exact_projection -1"
  "dt1e-3_cm1 -set time.dt=1e-3 -cpm_study_exact_projection -1"
  "dt8e-3_cm1 -set time.dt=8e-3 -cpm_study_exact_projection -1"
  "dt4e-3_cm1_surface -set time.dt=4e-3 -cpm_study_exact_projection -1 -cpm_study_exact_projection_region surface"
  "dt4e-3_cm1_interior -set time.dt=4e-3 -cpm_study_exact_projection -1 -cpm_study_exact_projection_region interior"
)
i=0
for j in "${jobs[@]}"; do
  run $j &
  i=$((i + 1)); [ $((i % 2)) -eq 0 ] && wait
done
wait
