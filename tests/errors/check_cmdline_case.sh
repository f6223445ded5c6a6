#!/bin/sh
# check_cmdline_case.sh EXE ARGS EXPECTED OUTDIR ROOT
#
# Like check_error_case.sh, for a bad command line: runs `EXE <the words of ARGS, @ROOT@ replaced
# by ROOT> -out OUTDIR` and checks a nonzero exit (1..125), the text of EXPECTED in the output,
# and that OUTDIR was not created.
set -u
[ $# -eq 5 ] || { echo "usage: $0 EXE ARGS EXPECTED OUTDIR ROOT" >&2; exit 2; }
exe=$1 args_file=$2 expected=$(head -n 1 "$3" | tr -d '\r') outdir=$4 root=$5
[ -n "$expected" ] || { echo "FAIL: '$3' has an empty first line" >&2; exit 2; }
if [ -e "$outdir" ]; then rmdir "$outdir" 2>/dev/null || { echo "FAIL: '$outdir' exists; remove it first" >&2; exit 2; }; fi
args=$(sed "s|@ROOT@|$root|g" "$args_file")
log=$(mktemp "${TMPDIR:-/tmp}/cpm_cmdline.XXXXXX") || exit 2
# shellcheck disable=SC2086 # the argument list is meant to split into words
timeout "${CPM_ERROR_TIMEOUT:-60}" ${CPM_ERROR_LAUNCHER:-} "$exe" $args -out "$outdir" >"$log" 2>&1
rc=$?
ok=1
if [ "$rc" -eq 0 ]; then echo "FAIL: accepted (exit status 0)"; ok=0; fi
if [ "$rc" -gt 125 ]; then echo "FAIL: crashed, was killed or timed out (exit status $rc)"; ok=0; fi
grep -F -q -- "$expected" "$log" || { echo "FAIL: output does not contain: $expected"; ok=0; }
if [ -e "$outdir" ]; then echo "FAIL: '$outdir' was created for a rejected command line"; ok=0; fi
if [ "$ok" -ne 1 ]; then echo "---- $exe $args -out $outdir (exit $rc)"; cat "$log"; echo "----"; fi
rm -f "$log"
[ "$ok" -eq 1 ]
