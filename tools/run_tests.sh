#!/usr/bin/env bash
# The whole test suite: install and build if needed, then ctest (C++ unit tests, MPI tests at 1, 2
# and 3 ranks, bad-input corpus) and pytest (Python layer and end-to-end physics cases); pytest
# lists its 20 slowest tests, to keep the suite inside its 20-minute budget.
set -uo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
"$here/tools/setup.sh" || exit 1
source "$here/tools/env.sh"
status=0
(cd "$here/build" && ctest --output-on-failure -j2) || status=1
cd "$here"
/usr/bin/python3 -m pytest -q -p no:cacheprovider --durations=20 python/tests tests/e2e || status=1
if [ $status -eq 0 ]; then echo "test suite: all passed"; else echo "test suite: FAILURES" >&2; fi
exit $status
