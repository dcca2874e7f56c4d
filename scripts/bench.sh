#!/usr/bin/env bash
# Builds and runs the simulator benchmark (bench/bench_sim.cpp) in Release.
# Usage: scripts/bench.sh [google-benchmark flags...]
#   e.g. scripts/bench.sh --benchmark_filter=single_integrator --benchmark_repetitions=5
# BUILD_DIR overrides the build directory (default: build).
set -euo pipefail

cd "$(dirname "${BASH_SOURCE[0]}")/.."
build_dir="${BUILD_DIR:-build}"

cmake -S . -B "${build_dir}" -DCMAKE_BUILD_TYPE=Release
cmake --build "${build_dir}" -j2 --target bench_sim

# Later flags win, so the caller's arguments override these defaults.
exec "${build_dir}/bin/bench_sim" --benchmark_min_time=1 --benchmark_counters_tabular=true "$@"
