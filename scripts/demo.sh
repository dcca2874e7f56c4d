#!/usr/bin/env bash
# The main job: installs what is missing, builds, runs the default scenario, prints the
# summary and writes the run directory with plots under runs/.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh
scenario=${1:-configs/default.yaml}
shift || true
build/bin/formation sim "$scenario" --plot "$@"
