#!/usr/bin/env bash
# The whole test suite: installs what is missing, builds, runs every CTest test (C++ unit,
# closed-loop and CLI tests, and the plot script's test).
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh
cd "${FORMATION_BUILD_DIR:-build}"
# --repeat until-pass:3: a lockstep multi-process run has been seen to stall (a reliable
# sample never delivered, every process timing out after 30 s) on this 2-core machine after
# tests that SIGKILL processes; until that is understood, a failed test is tried up to 3 times
# and the retry shows in the output. See the open issue.
ctest --output-on-failure -j2 --timeout 600 --repeat until-pass:3 "$@"
