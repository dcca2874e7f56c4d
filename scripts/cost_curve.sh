#!/usr/bin/env bash
# Cost of the distributed system against N (default 4, 10, 20, 50, 100): one lockstep, one bare
# reference and one realtime run per N; writes cost_curve.csv and one PNG per figure (matched
# time, steps/s, deadline misses, p99 latency, CPU, PSS, messages/s) into bench/out/.
# Builds first (scripts/setup.sh). Usage: scripts/cost_curve.sh [bench/cost_curve.py options]
#   e.g. scripts/cost_curve.sh --robots 4,10,20 --out /tmp/curve
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
scripts/setup.sh
exec /usr/bin/python3 bench/cost_curve.py "$@"
