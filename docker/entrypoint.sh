#!/bin/bash
# The containers' entrypoint (docker/compose.yaml), also what tests/hosts/netns_run.sh runs in
# each network namespace: what docker runs is tested without docker.
#
#   entrypoint.sh launcher [formation run options...]   the launcher host: formation run
#   entrypoint.sh join     [formation join options...]  any other host: formation join
#
# Environment:
#   FORMATION_SCENARIO  launcher: the scenario (with hosts:), default /formation/docker/scenario.yaml
#   FORMATION_DOMAIN    the run's DDS domain id (required; the same on every host)
#   FORMATION_LAUNCHER  join: the launcher host's address (as in the scenario's hosts)
#   FORMATION_ADDRESS   this host's address (default: the first address `hostname -I` prints)
#   FORMATION_OUT       where run directories go (default /runs)
#   FORMATION_BIN       the directory holding formation (default: found on PATH)
#   FORMATION_DISCOVERY  server: discovery through the launcher's Fast DDS discovery server (the
#                       launcher's container is the server; for large N), on every container;
#                       default: unicast simple discovery to exactly each process's peers
#   FORMATION_NETEM     e.g. "delay 20ms 5ms loss 1%": tc netem on FORMATION_NETEM_DEV (default
#                       eth0) before starting; needs NET_ADMIN and a kernel with sch_netem. It
#                       fails rather than run without the asked-for impairment.
set -euo pipefail

role=${1:-}
[ $# -gt 0 ] && shift
bin=${FORMATION_BIN:-$(dirname "$(command -v formation || echo /usr/local/bin/formation)")}
formation="$bin/formation"
: "${FORMATION_DOMAIN:?set FORMATION_DOMAIN to the DDS domain id of the run}"
out=${FORMATION_OUT:-/runs}
address=${FORMATION_ADDRESS:-$(hostname -I 2>/dev/null | awk '{print $1}')}
if [ -z "$address" ]; then
  echo "entrypoint: no address: set FORMATION_ADDRESS" >&2
  exit 2
fi

if [ -n "${FORMATION_NETEM:-}" ]; then
  dev=${FORMATION_NETEM_DEV:-eth0}
  # shellcheck disable=SC2086  # the impairment is a list of tc words
  if ! tc qdisc replace dev "$dev" root netem ${FORMATION_NETEM}; then
    echo "entrypoint: cannot apply netem '${FORMATION_NETEM}' on $dev (NET_ADMIN? sch_netem?)" >&2
    exit 1
  fi
  echo "entrypoint: $dev: netem ${FORMATION_NETEM}"
fi

discovery=()
case "$role" in
  launcher)
    scenario=${FORMATION_SCENARIO:-/formation/docker/scenario.yaml}
    [ "${FORMATION_DISCOVERY:-}" = server ] && discovery=(--discovery server)
    exec "$formation" run "$scenario" --domain "$FORMATION_DOMAIN" "${discovery[@]}" "$@"
    ;;
  join)
    : "${FORMATION_LAUNCHER:?set FORMATION_LAUNCHER to the address of the launcher host}"
    [ "${FORMATION_DISCOVERY:-}" = server ] && discovery=(--discovery-server)
    exec "$formation" join --launcher "$FORMATION_LAUNCHER" --address "$address" \
      --domain "$FORMATION_DOMAIN" --out "$out" "${discovery[@]}" "$@"
    ;;
  *)
    echo "usage: entrypoint.sh launcher|join [options...]" >&2
    exit 2
    ;;
esac
