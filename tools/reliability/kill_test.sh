#!/usr/bin/env bash
# The long "nothing lost" test: a 2-rank spill run killed (SIGKILL) at KILLS random moments, every
# output file checked after each kill, continued from its last checkpoint each time, and the end
# state compared bitwise with an uninterrupted run. Prints one line per kill.
#   tools/reliability/kill_test.sh [KILLS=20] [SEED=1] [END=1.2 s of simulated spill]
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
source "$here/tools/env.sh"
cd "$here"
CPM_KILLS="${1:-20}" CPM_KILL_SEED="${2:-1}" CPM_KILL_END="${3:-1.2}" /usr/bin/python3 -m pytest -q -s -p no:cacheprovider \
  "tests/e2e/test_faults.py::test_killed_at_random_moments_nothing_is_corrupt_and_the_run_completes"
