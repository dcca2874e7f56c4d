#!/usr/bin/env bash
# The main job: installs what is missing, builds, launches the distributed system on the
# default scenario (lockstep: 4 plants, 4 agents, leader and monitor over Fast DDS shared
# memory), prints live progress and the summary, and writes the run directory with plots.
# Extra arguments go to `formation run` (e.g. --mode realtime).
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh
scenario=configs/default.yaml
if [[ $# -gt 0 && $1 != -* ]]; then
  scenario=$1
  shift
fi
exec build/bin/formation run "$scenario" --plot "$@"
