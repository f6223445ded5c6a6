#!/usr/bin/env bash
# Reproduce the PySPH 1.0b2 2D dam-break peer data (pysph_front.csv) from
# scratch.  Non-interactive; needs only PyPI and a C/C++ compiler.
#
#   bash tools/bench/pysph_dambreak/run_pysph.sh
#
# Environment knobs (all optional):
#   PYSPH_WORK   scratch dir for the venv, compile cache and run output
#                (default /work/pysph_work)
#   TF           final time in s (default 0.76, i.e. T = t*sqrt(2g/a) = 3.37)
#   DXS          space-separated particle spacings (default "0.03 0.02")
#   SCHEMES      space-separated schemes (default "wcsph sisph iisph edac";
#                sisph is also run a second time as "sisph-fixdt", see below)
#   FINE_DXS     extra spacings run with wcsph only (default "0.01")
#   SKIP_EXISTING=1  do not re-run a case whose timing.json exists
#   OUT_DIR      where pysph_front*.csv, pysph_timing.csv and
#                extract_output.txt go (default: this script's directory)
#
# Runs are sequential and serial (no --openmp): on the 2-core machine,
# shared with other jobs, --openmp was slower (15.7 s vs 9.9 s for the same
# short wcsph dx=0.02 run).
set -euo pipefail

HERE="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
WORK="${PYSPH_WORK:-/work/pysph_work}"
VENV="$WORK/venv"
TF="${TF:-0.76}"
DXS="${DXS-0.03 0.02}"
SCHEMES="${SCHEMES-wcsph sisph iisph edac}"
OUT_DIR="${OUT_DIR:-$HERE}"
FINE_DXS="${FINE_DXS-0.01}"   # wcsph only; set FINE_DXS= to skip

# Resolve the default python3 on PATH (a pyenv shim here) to the real
# interpreter before HOME is changed below (pyenv may look under $HOME).
BASE_PY="$(python3 -c 'import sys; print(sys.executable)')"

mkdir -p "$WORK/home" "$WORK/runs"
# PySPH/compyle compile the generated SPH kernels into ~/.pysph/source (and
# pip caches into ~/.cache/pip): keep all of that inside the scratch dir.
export HOME="$WORK/home"

# ---------------------------------------------------------------- install
if ! "$VENV/bin/python" -c 'import pysph, sys; sys.exit(pysph.__version__ != "1.0b2")' 2>/dev/null; then
    # The default python3 on PATH (here pyenv's 3.11.7), not /usr/bin/python3.
    "$BASE_PY" -m venv "$VENV"
    # pysph 1.0b2 builds from the sdist under PEP 517 build isolation, with
    # build requirements numpy>=2,<3 and Cython>=0.20, so nothing needs to be
    # pre-installed.  --no-cache-dir: never reuse a locally cached cyarray
    # wheel that might have been built against numpy 1.x (that gives
    # "numpy.dtype size changed" at import).  Runtime versions pinned to the
    # set that was verified to work.
    "$VENV/bin/pip" install --no-cache-dir \
        "pysph==1.0b2" "numpy==2.4.6" "Cython==3.3.2" "cyarray==1.2" \
        "compyle==0.9.1" "Mako==1.4.3"
fi
"$VENV/bin/pip" freeze > "$WORK/pip_freeze.txt"
PY="$VENV/bin/python"
"$PY" -c 'import pysph; print("PySPH", pysph.__version__, pysph.__file__)'

# ------------------------------------------------------------------- runs
# Output every pfreq steps, chosen to give roughly 0.008 s between outputs.
pfreq() {  # scheme dx
    local base
    case "$1" in
        wcsph) base=50 ;;   # adaptive dt ~1.6e-4 s at dx=0.03
        sisph) base=10 ;;   # fixed dt = 0.125 h / sqrt(2 g H) = 7.8e-4 s
        iisph) base=10 ;;   # adaptive dt ~1e-3 s
        edac)  base=100 ;;  # fixed dt = 0.125 h / c0 = 7.8e-5 s
        *)     base=50 ;;
    esac
    "$PY" -c "print(max(1, round($base * 0.03 / $2)))"
}

RUNDIRS=()
run_one() {  # label scheme dx [extra pysph args...]
    local label="$1" scheme="$2" dx="$3"; shift 3
    local variant out pf
    # stock example at its default dx; at any other dx the stock example
    # keeps particle h and m at their dx=0.03 values, so use the consistent
    # variant (run_case.py) there.
    if [ "$dx" = "0.03" ]; then variant=stock; else variant=consistent; fi
    out="$WORK/runs/${label}_dx${dx}"
    RUNDIRS+=("$out")
    if [ "${SKIP_EXISTING:-0}" = 1 ] && [ -f "$out/timing.json" ]; then
        echo "== skip $out (exists)"; return 0
    fi
    rm -rf "$out"
    pf="$(pfreq "$scheme" "$dx")"
    echo "== $label: scheme=$scheme dx=$dx variant=$variant tf=$TF pfreq=$pf $* -> $out"
    local t0 t1 rc
    t0=$(date +%s.%N)
    set +e
    "$PY" "$HERE/run_case.py" "$variant" --scheme "$scheme" --dx "$dx" \
        --tf "$TF" --pfreq "$pf" -d "$out" -q "$@" \
        > "$WORK/runs/${label}_dx${dx}.stdout" 2>&1
    rc=$?
    set -e
    t1=$(date +%s.%N)
    "$PY" -c "print('   exit %d, total process wall (incl. kernel compile): %.1f s' % ($rc, $t1 - $t0))"
    # A run that dies (e.g. the dx=0.01 WCSPH segfault after its blow-up at
    # the left wall) is kept: the extractor uses its outputs up to the
    # blow-up and reports it as incomplete.
    echo "$label,$dx,$t0,$t1,$rc" >> "$WORK/runs/process_wall.csv"
}

for dx in $DXS; do
    for scheme in $SCHEMES; do
        run_one "$scheme" "$scheme" "$dx"
        if [ "$scheme" = sisph ]; then
            # The example computes dt = 0.125*h/sqrt(2 g H) for SISPH but then
            # rebuilds the solver with configure_solver(**kw) without it, so
            # the stock run uses the Solver default dt = 1e-3 s at every dx.
            # Also run with the intended dt, forced through --timestep.
            dt="$("$PY" -c "print(0.125*1.3*$dx/(2*9.81*2.0)**0.5)")"
            run_one sisph-fixdt sisph "$dx" --timestep "$dt"
        fi
    done
done
# One finer WCSPH run.  Observed: at dx=0.01 the stock WCSPH set-up blows up
# at the left wall near the column top (t ~ 0.38 s, T ~ 1.7; speeds reach
# 90 m/s, dt collapses) and the process then segfaults at t ~ 0.41 s after
# ~7 min; kept for the record, the extractor cuts its data at the blow-up.
for dx in $FINE_DXS; do
    run_one wcsph wcsph "$dx"
done

# ---------------------------------------------------------------- extract
if [ "${#RUNDIRS[@]}" -gt 0 ]; then
    "$PY" "$HERE/extract_front.py" --out "$OUT_DIR/pysph_front.csv" \
        --timing-out "$OUT_DIR/pysph_timing.csv" "${RUNDIRS[@]}" \
        | tee "$OUT_DIR/extract_output.txt"
fi
