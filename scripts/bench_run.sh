#!/usr/bin/env bash
# Benchmarks the distributed system (formation run) for N = 4, 10, 20 robots: lockstep steps/s,
# realtime deadline misses and latency at 100 Hz, launch-to-matched time, PSS per process.
# Builds first (scripts/setup.sh). Usage: scripts/bench_run.sh [bench/bench_run.py options]
#   e.g. scripts/bench_run.sh --robots 4,20 --repeats 3 --json bench.json
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
scripts/setup.sh
exec /usr/bin/python3 bench/bench_run.py "$@"
