#!/usr/bin/env bash
# PPE solver study over a T2 run: checkpoints at three phases (the wave on the beach, the impact
# on the seawall, the overtopping), then STEPS steps from each with each solver variant, REPEATS
# times interleaved. Prints the median PPE solve time, PCSetUp + KSPSolve (PETSc logs the
# preconditioner set-up outside the KSPSolve event), and the mean iterations.
# Usage: tools/bench/ppe_phases.sh [L0=0.02] [STEPS=50] [REPEATS=3]
# PPE_PHASES_DIR=DIR keeps the three checkpoints in DIR/ck_* and reuses them on the next call (at
# l0 = 0.005 the run to 8.2 s takes about an hour; the variants another quarter), and leaves the
# variants' runs in DIR/v_* until the next call.
set -euo pipefail
# The body is one compound command, read whole before it runs: bash reads a script as it goes,
# so an edit to the file while a long benchmark runs would otherwise break it mid-way.
{
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
source "$here/tools/env.sh"
source "$here/tools/bench/machine.sh"
l0="${1:-0.02}"; steps="${2:-50}"; repeats="${3:-3}"
dt=$(/usr/bin/python3 -c "print(0.1 * $l0)")
keep="${PPE_PHASES_DIR:-}"
work="${keep:-$(mktemp -d)}"; mkdir -p "$work"
exe="$here/build/cpm_petsc"
machine_line
# phase -> simulated time (T2: the crest passes g1 at 4.61 s, hits the S1 wall at ~7.8 s, overtops until ~8.5 s)
declare -A T=([early]=4.0 [impact]=7.7 [overtopping]=8.2)
prev=""
for ph in early impact overtopping; do
  if [ -f "$work/ck_$ph/checkpoint.h5" ]; then echo "reusing $work/ck_$ph"; prev=$ph; continue; fi
  n=$(/usr/bin/python3 -c "print(round(${T[$ph]} / $dt))")
  if [ -z "$prev" ]; then
    mpirun -n 2 "$exe" -case "$here/cases/t2.yaml" -out "$work/run" -set resolution.l0="$l0" -set time.dt="$dt" -set time.mode=fixed \
      -set output.snapshot_interval=0 -set output.monitor_every=0 -cpm_max_steps "$n" > "$work/run_$ph.log"
  else
    mpirun -n 2 "$exe" -restart "$work/run/checkpoint.h5" -set output.monitor_every=0 -cpm_max_steps "$n" > "$work/run_$ph.log"
  fi
  # a restart reads the run's time series next to its checkpoint: keep the whole directory
  rm -f "$work/run/.cpm_lock"; cp -r "$work/run" "$work/ck_$ph"; prev=$ph
done
variants=(
  "default|"
  "symmetric smoother (PETSc's default)|-ppe_pc_hypre_boomeramg_relax_type_all symmetric-SOR/Jacobi"
  "bcgs + hypre|-ppe_ksp_type bcgs"
  "fgmres + hypre|-ppe_ksp_type fgmres"
  "strong_threshold 0.25|-ppe_pc_hypre_boomeramg_strong_threshold 0.25"
  "strong_threshold 0.7|-ppe_pc_hypre_boomeramg_strong_threshold 0.7"
  "agg_nl 0|-ppe_pc_hypre_boomeramg_agg_nl 0"
  "Falgout coarsening, classical interp.|-ppe_pc_hypre_boomeramg_coarsen_type Falgout -ppe_pc_hypre_boomeramg_interp_type classical -ppe_pc_hypre_boomeramg_P_max 0"
  "AMG on the whole matrix (drop_tol 0)|-ppe_pc_drop_tol 0"
  "drop_tol 0.5|-ppe_pc_drop_tol 0.5"
  "reuse up to 10 steps|-ppe_pc_reuse_max 10"
  "gamg|-ppe_pc_type gamg"
  "bjacobi + ilu|-ppe_pc_type bjacobi -ppe_sub_pc_type ilu"
)
rm -rf "$work"/v_*  # a kept directory's variants from an earlier call must not be read as this call's
for r in $(seq 1 "$repeats"); do
  for ph in early impact overtopping; do
    for k in "${!variants[@]}"; do
      opts="${variants[$k]#*|}"
      step0=$(/usr/bin/python3 -c "import h5py; print(int(h5py.File('$work/ck_$ph/checkpoint.h5')['state'].attrs['step']))")
      # shellcheck disable=SC2086
      mpirun -n 2 "$exe" -restart "$work/ck_$ph/checkpoint.h5" -out "$work/v_${ph}_${k}_$r" -set output.monitor_every=0 -set output.timeseries_interval=0 \
        -cpm_max_steps $((step0 + steps)) $opts > "$work/v_${ph}_${k}_$r.log" 2>&1 || true
    done
  done
done
/usr/bin/python3 - "$work" "$repeats" "${#variants[@]}" "${variants[@]}" <<'PY'
import csv, json, os, statistics, sys
import h5py
work, repeats, nv = sys.argv[1], int(sys.argv[2]), int(sys.argv[3])
step0 = {ph: int(h5py.File(f"{work}/ck_{ph}/checkpoint.h5", "r")["state"].attrs["step"]) for ph in ("early", "impact", "overtopping")}
names = [v.split("|")[0] for v in sys.argv[4:4 + nv]]
print(f"\n{'variant':36s}" + "".join(f"{ph:>24s}" for ph in ("early", "impact", "overtopping")))
print(f"{'':36s}" + "".join(f"{'PCSetUp+KSPSolve s / its':>24s}" for _ in range(3)))
for k, name in enumerate(names):
    row, bad = f"{name:36s}", 0
    for ph in ("early", "impact", "overtopping"):
        t, its = [], []
        for r in range(1, repeats + 1):
            f = f"{work}/v_{ph}_{k}_{r}/summary.json"
            s = json.load(open(f)) if os.path.exists(f) else {"status": "missing"}
            if s.get("status") != "completed":
                bad += 1
                why = s.get("failure", "no summary")
                continue
            t.append(s["phases_s"]["ppe_pc_setup"] + s["phases_s"]["ppe_ksp_solve"])
            # this segment's steps only (summary.json's mean covers the whole run since t = 0)
            with open(f"{work}/v_{ph}_{k}_{r}/timeseries.csv") as fh:
                rows = list(csv.DictReader(fh))
            seg = [float(x["ppe_iterations"]) for x in rows if int(x["step"]) > step0[ph]]
            its.append(sum(seg) / len(seg))
        row += f"{'failed' if not t else f'{statistics.median(t):.3f} / {statistics.median(its):.1f}':>24s}"
    print(row)
    if bad:
        print(f"{'':36s}  failed {bad} of {3 * repeats}: {why[:150]}")
PY
[ -n "$keep" ] || rm -rf "$work"
exit
}
