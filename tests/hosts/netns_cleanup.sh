#!/bin/bash
# netns_run.sh fails on purpose while both hosts run (--abort-midway): afterwards none of the
# processes that ran in its namespaces is alive and both namespaces are gone.
#   netns_cleanup.sh BIN_DIR SOURCE_DIR WORK_DIR DOMAIN
set -uo pipefail
bin=$1 src=$2 work=$3 domain=$4
"$src/tests/hosts/netns_run.sh" "$bin" "$src" "$work" "$domain" --abort-midway
rc=$?
[ $rc = 77 ] && exit 77
[ $rc = 1 ] || { echo "FAILED: netns_run.sh --abort-midway exited $rc, expected 1"; exit 1; }
tag=$(cat "$work/tag")
[ -s "$work/pids" ] || { echo "FAILED: no processes were recorded while both hosts ran"; exit 1; }
echo "$(wc -l <"$work/pids") processes ran in the namespaces"
[ "$(wc -l <"$work/pids")" -ge 10 ] || { echo "FAILED: fewer than the run's 10 processes ran"; exit 1; }
for p in $(cat "$work/pids"); do
  if kill -0 "$p" 2>/dev/null; then echo "FAILED: process $p is still alive"; exit 1; fi
done
if ip netns list | grep -q "^$tag"; then echo "FAILED: namespaces $tag* remain"; exit 1; fi
echo "PASSED: every process ended and both namespaces are gone"
