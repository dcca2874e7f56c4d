#!/usr/bin/env bash
# Runs `formation run` many times back to back (one domain id of 100-140 each, in turn) and
# writes one CSV row per run: exit code, wall time, steps/s, lockstep re-sends, slowest step,
# aborts in the logs, last stderr line; prints the failure counts at the end.
# Builds first (scripts/setup.sh). Usage: scripts/repeat_runs.sh [bench/repeat_runs.py options]
#   e.g. scripts/repeat_runs.sh --runs 100 --robots 4 --csv repeat.csv
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
scripts/setup.sh
exec /usr/bin/python3 bench/repeat_runs.py "$@"
