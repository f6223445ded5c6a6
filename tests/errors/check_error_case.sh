#!/bin/sh
# check_error_case.sh EXE YAML EXPECTED OUTDIR
#
# Runs `EXE -case YAML -out OUTDIR` and checks that the case is rejected properly:
#   1. the exit status is nonzero (1..125; a crash/signal or a timeout is a failure),
#   2. stdout+stderr contain the first line of the EXPECTED file (a fixed substring),
#   3. OUTDIR was not created.
# Exits 0 if all three hold, 1 otherwise (2 for usage errors).
# Optional: CPM_ERROR_LAUNCHER (e.g. "mpiexec -n 1") is put in front of EXE;
#           CPM_ERROR_TIMEOUT seconds (default 60) if `timeout` is available.
set -u
if [ $# -ne 4 ]; then
  echo "usage: $0 EXE YAML EXPECTED OUTDIR" >&2
  exit 2
fi
exe=$1 yaml=$2 expected_file=$3 outdir=$4
if [ ! -r "$expected_file" ]; then
  echo "FAIL: cannot read expected file '$expected_file'" >&2
  exit 2
fi
expected=$(head -n 1 "$expected_file" | tr -d '\r')
if [ -z "$expected" ]; then
  echo "FAIL: '$expected_file' has an empty first line" >&2
  exit 2
fi
# A leftover empty directory from an earlier run may be removed; anything else is refused.
if [ -e "$outdir" ]; then
  rmdir "$outdir" 2>/dev/null || { echo "FAIL: output directory '$outdir' already exists and is not empty; remove it first" >&2; exit 2; }
fi

to=""
if command -v timeout >/dev/null 2>&1; then to="timeout ${CPM_ERROR_TIMEOUT:-60}"; fi
log=$(mktemp "${TMPDIR:-/tmp}/cpm_error_case.XXXXXX") || exit 2
# shellcheck disable=SC2086 # launcher and timeout are meant to split into words
$to ${CPM_ERROR_LAUNCHER:-} "$exe" -case "$yaml" -out "$outdir" >"$log" 2>&1
rc=$?

ok=1
if [ "$rc" -eq 0 ]; then
  echo "FAIL: '$exe' accepted '$yaml' (exit status 0)"; ok=0
elif [ "$rc" -gt 125 ]; then
  echo "FAIL: '$exe' on '$yaml' crashed, was killed or timed out (exit status $rc)"; ok=0
fi
if ! grep -F -q -- "$expected" "$log"; then
  echo "FAIL: output does not contain the expected text: $expected"; ok=0
fi
if [ -e "$outdir" ]; then
  echo "FAIL: output directory '$outdir' was created for a rejected case"; ok=0
fi
if [ "$ok" -ne 1 ]; then
  echo "---- output of: $exe -case $yaml -out $outdir (exit status $rc)"
  cat "$log"
  echo "----"
fi
rm -f "$log"
[ "$ok" -eq 1 ]
