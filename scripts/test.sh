#!/usr/bin/env bash
# The whole test suite: installs what is missing, builds, runs every CTest test (C++ unit,
# closed-loop and CLI tests, and the plot script's test).
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh
cd "${FORMATION_BUILD_DIR:-build}"
# Every test runs once: a flaky test is a bug, never retried.
ctest --output-on-failure -j2 --timeout 600 "$@"
