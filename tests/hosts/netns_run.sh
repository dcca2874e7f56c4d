#!/bin/bash
# A run on two hosts with separate network stacks: two network namespaces joined by a veth
# pair (10.231.0.1 and 10.231.0.2), each running docker/entrypoint.sh as a container would
# (launcher in one, join in the other), over UDP only. Root only; exit 77 (skipped) otherwise.
#
#   netns_run.sh BIN_DIR SOURCE_DIR WORK_DIR DOMAIN [--abort-midway]
#
# Checks: a lockstep run equals `formation sim` byte for byte (with unicast simple discovery,
# and again through the launcher's discovery server); a realtime run converges, its
# summary reports the field host's clock offset and links.csv every link; the run directory on
# the launcher's side holds the other host's logs. With tc netem (not in every kernel), a
# realtime run with delay and loss on the veth shows them in links.csv on the crossing links.
# Everything it started, and both namespaces, are removed on every exit (trap); with
# --abort-midway it fails on purpose while both sides run, to prove that (tests/CMakeLists.txt
# checks nothing is left). Its traffic never leaves the two namespaces it created.
set -uo pipefail

bin=$1 src=$2 work=$3 domain=$4
abort_midway=${5:-}
skip() {
  echo "SKIPPED: $*"
  exit 77
}
fail() {
  echo "FAILED: $*"
  exit 1
}
[ "$(id -u)" = 0 ] || skip "needs root to create network namespaces (ip netns)"
command -v ip >/dev/null || skip "no ip command (iproute2)"

tag="fmt$$"
A="${tag}a" B="${tag}b"
pids=()
rm -rf "$work" && mkdir -p "$work"
echo "$tag" >"$work/tag"

cleanup() {
  local p ns
  for p in "${pids[@]}"; do kill -TERM "$p" 2>/dev/null; done
  for _ in $(seq 50); do  # up to 5 s for them to end
    local alive=0
    for p in "${pids[@]}"; do kill -0 "$p" 2>/dev/null && alive=1; done
    [ $alive = 0 ] && break
    sleep 0.1
  done
  for ns in "$A" "$B"; do
    # Whatever still runs in our namespaces (children of what we started) is ours.
    for p in $(ip netns pids "$ns" 2>/dev/null); do kill -KILL "$p" 2>/dev/null; done
    ip netns del "$ns" 2>/dev/null
  done
  echo "cleanup: namespaces $A $B removed, ${#pids[@]} started processes ended"
}
trap cleanup EXIT

ip netns add "$A" || skip "cannot create a network namespace"
ip netns add "$B" || fail "cannot create the second network namespace"
# The veth is created inside A with its peer inside B: it never exists in this host's namespace.
ip -n "$A" link add vA type veth peer name vB netns "$B" || fail "cannot create the veth pair"
ip -n "$A" addr add 10.231.0.1/24 dev vA
ip -n "$B" addr add 10.231.0.2/24 dev vB
for ns in "$A" "$B"; do ip -n "$ns" link set lo up; done
ip -n "$A" link set vA up
ip -n "$B" link set vB up
# Fast DDS takes only running interfaces: wait for the carrier on both ends (bounded: 10 s).
for _ in $(seq 100); do
  ip -n "$A" -br link show vA | grep -q " UP " && ip -n "$B" -br link show vB | grep -q " UP " && break
  sleep 0.1
done
ip -n "$B" -br link show vB | grep -q " UP " || fail "the veth did not come up within 10 s"

scenario="$src/tests/hosts/two_hosts.yaml"
entry="$src/docker/entrypoint.sh"

# One run: join in B (background), launcher in A (foreground, bounded). $1: name; rest: options
# for formation run. Environment for the join side: NETEM (optional).
run_pair() {
  local name=$1
  shift
  ip netns exec "$B" env FORMATION_DOMAIN="$domain" FORMATION_LAUNCHER=10.231.0.1 \
    FORMATION_ADDRESS=10.231.0.2 FORMATION_OUT="$work/$name-join" FORMATION_BIN="$bin" \
    FORMATION_NETEM="${NETEM:-}" FORMATION_NETEM_DEV=vB FORMATION_DISCOVERY="${DISCOVERY:-}" \
    "$entry" join --timeout 120 >"$work/$name-join.out" 2>&1 &
  local join=$!
  pids+=("$join")
  if [ "$abort_midway" = "--abort-midway" ]; then
    ip netns exec "$A" env FORMATION_DOMAIN="$domain" FORMATION_ADDRESS=10.231.0.1 \
      FORMATION_SCENARIO="$scenario" FORMATION_BIN="$bin" \
      "$entry" launcher --out "$work/$name" --quiet "$@" >"$work/$name.out" 2>&1 &
    pids+=("$!")
    for _ in $(seq 600); do  # until the field host's agents run (bounded: 60 s)
      [ -n "$(ip netns pids "$B" | head -2 | tail -1)" ] && \
        [ "$(ip netns pids "$B" | wc -l)" -ge 3 ] && break
      sleep 0.1
    done
    echo "$(ip netns pids "$A" | wc -l) processes in $A, $(ip netns pids "$B" | wc -l) in $B"
    ip netns pids "$A" >"$work/pids"
    ip netns pids "$B" >>"$work/pids"
    fail "aborting on purpose while both hosts run (--abort-midway)"
  fi
  timeout 240 ip netns exec "$A" env FORMATION_DOMAIN="$domain" FORMATION_ADDRESS=10.231.0.1 \
    FORMATION_SCENARIO="$scenario" FORMATION_BIN="$bin" FORMATION_DISCOVERY="${DISCOVERY:-}" \
    "$entry" launcher --out "$work/$name" "$@" >"$work/$name.out" 2>&1 &
  local launcher=$!
  pids+=("$launcher")
  if [ -n "${FAULT:-}" ]; then
    # A live fault from the field host, once its processes run (bounded: 60 s); the tool itself
    # waits until every process of the run has matched it.
    for _ in $(seq 600); do
      grep -q "starting" "$work/$name-join.out" && break
      sleep 0.1
    done
    # shellcheck disable=SC2086  # FAULT is a list of options
    ip netns exec "$B" "$bin/formation" fault --launcher 10.231.0.1 --address 10.231.0.2 \
      --domain "$domain" --timeout 30 $FAULT >"$work/$name-fault.out" 2>&1
    local frc=$?
    cat "$work/$name-fault.out"
    [ $frc = 0 ] || fail "$name: formation fault exited $frc"
  fi
  wait "$launcher"
  local rc=$?
  wait "$join"
  local jrc=$?
  cat "$work/$name.out" | grep -v "^t " | tail -20
  echo "--- join side:"
  cat "$work/$name-join.out"
  [ $rc = 0 ] || fail "$name: formation run exited $rc"
  [ $jrc = 0 ] || fail "$name: formation join exited $jrc"
}

# Values of summary.json and links.csv, and the checks on them (Debian's python3).
check() {
  /usr/bin/python3 - "$@" <<'EOF'
import csv, json, math, sys
kind, run = sys.argv[1], sys.argv[2]
s = json.load(open(f"{run}/summary.json"))
clock = s["clock"]
hosts = {h["name"]: h for h in clock["hosts"]}
field = hosts["field"]
problems = []
if clock["run_clock"] != "CLOCK_REALTIME": problems.append(f"run clock {clock['run_clock']}")
if not field.get("joined"): problems.append("field did not join")
# Two namespaces of one machine share one CLOCK_REALTIME: the measured offset is the error.
if abs(field["offset_s"]) > 2e-3: problems.append(f"clock offset {field['offset_s']} s")
if not 0 < field["rtt_s"] < 0.05: problems.append(f"round trip {field['rtt_s']} s")
if field["probes"] < 8: problems.append(f"{field['probes']} probes answered")
import os
for f in ["agent2.log", "agent2.stats.json", "agent3.stats.json", "plant2.stats.json"]:
    if not os.path.exists(f"{run}/logs/{f}"): problems.append(f"logs/{f} missing")
links = list(csv.DictReader(open(f"{run}/links.csv")))
print(f"{kind}: clock offset {1e3*field['offset_s']:+.3f} ms, round trip {1e3*field['rtt_s']:.3f} ms, "
      f"{len(links)} links, final formation error {s['final_formation_error']:.3g} m")
if len(links) != 8: problems.append(f"{len(links)} links in links.csv, expected 8")
crossing = {("0", "3"), ("3", "0"), ("1", "2"), ("2", "1")}
if kind == "realtime":  # link 1 -> 2 taken down by `formation fault` from the field host
    if s["final_formation_error"] > 0.05: problems.append(f"final formation error {s['final_formation_error']}")
    rows = list(csv.reader(open(f"{run}/faults.csv")))[1:]
    if len(rows) != 1 or "down" not in rows[0][-1]: problems.append(f"faults.csv: {rows}")
    else:
        fault_step = float(rows[0][0]) / 0.01
        for l in links:
            got = int(l["delivered"])
            if (l["from"], l["to"]) == ("1", "2"):
                print(f"  link 1->2 down from t = {rows[0][0]} s: {got} of {l['sent']} delivered")
                if abs(got - fault_step) > 25: problems.append(f"link 1-2 delivered {got}, down from step {fault_step:.0f}")
            elif float(l["delivery_ratio"]) < 0.9:
                problems.append(f"link {l['from']}-{l['to']} delivered {l['delivery_ratio']}")
if kind == "netem":  # 20 ms on vB's egress: one direction of each crossing pair
    age = {(l["from"], l["to"]): float(l["age_p50_s"]) for l in links}
    for (a, b), v in sorted(age.items()):
        across = (a, b) in crossing
        print(f"  link {a}->{b} {'crosses' if across else 'local  '}: age p50 {1e3*v:.2f} ms")
        if not across and v > 0.02: problems.append(f"local link {a}-{b} age {v}")
    for a, b in [("0", "3"), ("1", "2")]:
        if max(age[(a, b)], age[(b, a)]) < 0.02: problems.append(f"crossing pair {a}-{b}: no 20 ms age")
if problems:
    print("FAILED:", "; ".join(problems)); sys.exit(1)
EOF
}

run_pair lockstep --mode lockstep
"$bin/formation" sim "$scenario" --quiet --out "$work/sim" || fail "formation sim"
for f in states.csv metrics.csv; do
  cmp "$work/sim/$f" "$work/lockstep/$f" || fail "lockstep on two hosts: $f differs from formation sim's"
done
echo "lockstep on two hosts: states.csv and metrics.csv equal formation sim's"
check lockstep "$work/lockstep" || fail "lockstep run"

# Discovery through the launcher's discovery server (the compose file's FORMATION_DISCOVERY=server).
DISCOVERY=server run_pair dserver --mode lockstep
for f in states.csv metrics.csv; do
  cmp "$work/sim/$f" "$work/dserver/$f" || fail "lockstep through a discovery server: $f differs from formation sim's"
done
echo "lockstep on two hosts through the launcher's discovery server: states.csv and metrics.csv equal formation sim's"
check lockstep "$work/dserver" || fail "discovery-server run"

# The fault races the run's first samples: when one sample of 1 -> 2 gets through first, the
# default stale-neighbour policy (hold) keeps agent 2 on it for the whole run and the formation
# settles 0.26 m off (seen once in CI). drop leaves the stale neighbour out, whichever way the
# race goes.
FAULT="--link 1-2 --down" run_pair realtime --mode realtime --set realtime.stale_neighbour=drop
check realtime "$work/realtime" || fail "realtime run"

# tc netem on the veth (the field side), where the kernel has it.
if ip netns exec "$B" tc qdisc add dev vB root netem delay 1ms 2>/dev/null; then
  ip netns exec "$B" tc qdisc del dev vB root
  NETEM="delay 20ms loss 2%" run_pair netem --mode realtime
  check netem "$work/netem" || fail "netem run"
else
  echo "SKIPPED (part): tc netem is not available in this kernel; the delay/loss run on the veth did not run"
fi
echo "PASSED"
