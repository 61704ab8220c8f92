#!/usr/bin/env bash
# two_host.sh BUILD_DIR SOURCE_DIR DOMAIN [DURATION_S]
#
# The two-site deployment of docs/deploy.md, with two network namespaces as
# the two hosts: "master" and "slave", joined by a veth pair with
# 203.0.113.1/24 and 203.0.113.2/24 (TEST-NET-3, only inside the namespaces;
# nothing touches the host's own interfaces). Each site runs its processes
# with deploy/cyclonedds/two-host.xml pinned to its veth end by name and the
# two addresses as peers — multicast off, so discovery is the unicast the
# real deployment uses:
#   master: plant_sim --manipulators master, master_node, function_coordinator
#   slave:  plant_sim --manipulators slave, slave_node
#
#  1. lockstep, 3 s: every process completes every tick, no sample rejected;
#  2. realtime at 1 kHz, DURATION_S (20): the same, and each site's plant_sim
#     misses at most 1 % of its deadlines (one retry, as in realtime_default:
#     a shared 2-vCPU VM sometimes wakes the plant late);
#  3. for comparison, the same realtime run with both sites in one namespace
#     on its loopback; the latency figures of both are printed.
# There is no recorder here (the launcher's runs only on one host), so the
# control-quality bars are not checked; the processes' own reports are.
# Cleans up its namespaces whatever happens. Exit 77 (ctest: skipped) where
# namespaces cannot be made (no root / CAP_NET_ADMIN, no iproute2).
set -euo pipefail
build=$1 src=$2 domain=$3 duration=${4:-20}

skip() { echo "SKIP: $*"; exit 77; }
fail() { echo "FAIL: $*" >&2; exit 1; }
command -v ip >/dev/null 2>&1 || skip "ip (iproute2) not found: apt-get install iproute2"
command -v python3 >/dev/null 2>&1 || skip "python3 not found"

tag="t$$"
ns_m="teleop-$tag-master" ns_s="teleop-$tag-slave"
veth_m="tm$tag" veth_s="ts$tag"  # <= 15 characters
addr_m=203.0.113.1 addr_s=203.0.113.2
work=$(mktemp -d "${TMPDIR:-/tmp}/teleop-it-two_host.XXXXXX")
pids=()
made_ns=()
# shellcheck disable=SC2317  # invoked by the trap
cleanup() {
  local rc=$?
  for p in "${pids[@]}"; do kill "$p" 2>/dev/null || true; done
  wait 2>/dev/null || true
  # Deleting a namespace deletes the veth end inside it, and so the pair.
  for ns in "${made_ns[@]}"; do ip netns del "$ns" 2>/dev/null || true; done
  ip link del "$veth_m" 2>/dev/null || true
  if [ "$rc" -ne 0 ] && [ "$rc" -ne 77 ]; then
    echo "--- two_host.sh failed (rc=$rc); logs:" >&2
    for f in "$work"/*/*.log; do [ -f "$f" ] && { echo "== $f" >&2; tail -n 8 "$f" >&2; }; done
  fi
  rm -rf "$work"
}
trap cleanup EXIT

for ns in "$ns_m" "$ns_s"; do
  if ! err=$(ip netns add "$ns" 2>&1); then skip "cannot create network namespaces ($err): needs root or CAP_NET_ADMIN"; fi
  made_ns+=("$ns")
done
ip link add "$veth_m" type veth peer name "$veth_s" || skip "cannot create a veth pair"
ip link set "$veth_m" netns "$ns_m"
ip link set "$veth_s" netns "$ns_s"
ip -n "$ns_m" addr add "$addr_m/24" dev "$veth_m"
ip -n "$ns_s" addr add "$addr_s/24" dev "$veth_s"
for ns in "$ns_m" "$ns_s"; do ip -n "$ns" link set lo up; done
ip -n "$ns_m" link set "$veth_m" up
ip -n "$ns_s" link set "$veth_s" up
# One UDP datagram from the master namespace to the slave one (no ping on a
# minimal Debian).
ip netns exec "$ns_s" python3 -c '
import socket, sys
s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
s.bind((sys.argv[1], 7399)); s.settimeout(5)
print("ready", flush=True)
sys.exit(0 if s.recv(16) == b"hello" else 1)' "$addr_s" > "$work/udp.out" 2>&1 &
udp=$!
for _ in $(seq 100); do grep -q ready "$work/udp.out" 2>/dev/null && break; sleep 0.05; done
ip netns exec "$ns_m" python3 -c '
import socket, sys
socket.socket(socket.AF_INET, socket.SOCK_DGRAM).sendto(b"hello", (sys.argv[1], 7399))' "$addr_s"
wait $udp || fail "the namespaces cannot reach each other over the veth pair: $(cat "$work/udp.out")"

scenario="$src/scenarios/default.yaml"
profile="$src/deploy/cyclonedds/two-host.xml"

# run LABEL MODE SECONDS SPLIT: SPLIT=two puts the sites in their own
# namespaces; one puts both in the master namespace on its loopback.
run() {
  local label=$1 mode=$2 seconds=$3 split=$4 dir="$work/$1"
  mkdir -p "$dir"
  local m_env=(TELEOP_DDS_INTERFACE="$veth_m" TELEOP_PEER_MASTER="$addr_m" TELEOP_PEER_SLAVE="$addr_s")
  local s_env=(TELEOP_DDS_INTERFACE="$veth_s" TELEOP_PEER_MASTER="$addr_m" TELEOP_PEER_SLAVE="$addr_s")
  local s_ns=$ns_s
  if [ "$split" = one ]; then
    m_env=(TELEOP_DDS_INTERFACE=lo TELEOP_PEER_MASTER=127.0.0.1 TELEOP_PEER_SLAVE=127.0.0.1)
    s_env=("${m_env[@]}")
    s_ns=$ns_m
  fi
  local common=("$scenario" --mode "$mode" --domain "$domain" --duration "$seconds"
                --dds-config "$profile" --startup-timeout 60)
  local names=() run_pids=()
  start() {  # NAME master|slave PROGRAM [ARGS...]
    local name=$1 site=$2 program=$3 ns=$ns_m
    local -a site_env=("${m_env[@]}")
    if [ "$site" = slave ]; then ns=$s_ns site_env=("${s_env[@]}"); fi
    shift 3
    ip netns exec "$ns" env "${site_env[@]}" timeout $((seconds + 90)) "$build/$program/$program" \
      "${common[@]}" --report "$dir/$name.json" "$@" > "$dir/$name.log" 2>&1 &
    run_pids+=($!)
    pids+=($!)
    names+=("$name")
  }
  start plant_master master plant_sim --manipulators master
  start master_node master master_node
  start function_coordinator master function_coordinator
  start plant_slave slave plant_sim --manipulators slave
  start slave_node slave slave_node
  local i rc
  for i in "${!names[@]}"; do
    rc=0
    wait "${run_pids[$i]}" || rc=$?
    [ "$rc" -eq 0 ] || fail "$label: ${names[$i]} exited $rc"
  done
}

# Checks LABEL's reports; prints the figures; rc 1 if a bar is missed.
check() {
  python3 - "$work/$1" "$2" "$3" <<'PY'
import datetime, json, re, sys
d, mode, seconds = sys.argv[1], sys.argv[2], float(sys.argv[3])
ticks = round(seconds * 1000)
good = True
for name in ("plant_master", "plant_slave", "master_node", "slave_node", "function_coordinator"):
    r = json.load(open("%s/%s.json" % (d, name)))
    # A node counts the ticks it acted on: in realtime a tick can be lost
    # (best-effort, keep-last 1), and a late duplicate is dropped and
    # counted as rejected; the plant and the coordinator see every tick.
    realtime = mode == "realtime"
    need = int(0.99 * ticks) if realtime and name.endswith("_node") else ticks
    max_rejected = ticks // 100 if realtime else 0
    problems = []
    if r["exit_code"] != 0:
        problems.append("exit code %d" % r["exit_code"])
    if r["ticks"] < need:
        problems.append("ticks %d < %d" % (r["ticks"], need))
    if r["rejected_samples"] > max_rejected:
        problems.append("rejected %d > %d" % (r["rejected_samples"], max_rejected))
    line = "%-20s ticks %d/%d, rejected %d" % (name, r["ticks"], ticks, r["rejected_samples"])
    if "no_fresh_command_ticks" in r:
        line += ", no fresh command %d" % r["no_fresh_command_ticks"]
    if realtime and name.startswith("plant"):
        if r["deadline_miss_fraction"] > 0.01:
            problems.append("deadline misses %.4f > 0.01" % r["deadline_miss_fraction"])
        line += ", deadline misses %.4f (overruns %d), latency p50 %.1f us, p99 %.1f us, max %.1f us" % (
            r["deadline_miss_fraction"], r["plant_overruns"], r["latency_p50_us"], r["latency_p99_us"],
            r["latency_max_us"])
    print("  %s %s%s" % ("ok  " if not problems else "FAIL", line, "" if not problems else ": " + "; ".join(problems)))
    good &= not problems
# When each site's plant_sim released tick 0 (its "all peers ready" line).
starts = {}
for name in ("plant_master", "plant_slave"):
    for l in open("%s/%s.log" % (d, name)):
        if "all peers ready" in l:
            starts[name] = datetime.datetime.strptime(l[:23], "%Y-%m-%d %H:%M:%S.%f")
if len(starts) == 2:
    offset_ms = (starts["plant_slave"] - starts["plant_master"]).total_seconds() * 1e3
    print("  the two plant_sims started %.0f ms apart" % offset_ms)
    if not good and mode == "realtime" and abs(offset_ms) >= 1:
        print("  (each site's plant_sim starts its own tick clock: a start offset of a tick or more leaves the\n"
              "   coordinator matching tick k of one site with an older one of the other)")
sys.exit(0 if good else 1)
PY
}

echo "two hosts: $ns_m ($veth_m $addr_m) <-> $ns_s ($veth_s $addr_s), domain $domain"
run lockstep lockstep 3 two
echo "lockstep across the namespaces, 3 s:"
check lockstep lockstep 3 || fail "lockstep across the namespaces"

for attempt in 1 2; do
  run "realtime$attempt" realtime "$duration" two
  echo "realtime across the namespaces, ${duration} s (attempt $attempt):"
  if check "realtime$attempt" realtime "$duration"; then
    run "one_host$attempt" realtime "$duration" one
    echo "for comparison, both sites in one namespace on loopback, ${duration} s:"
    check "one_host$attempt" realtime "$duration" || echo "  (the comparison run missed a bar: not a two-host failure)"
    exit 0
  fi
done
fail "the realtime run across the namespaces missed a bar twice"
