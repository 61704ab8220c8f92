#!/usr/bin/env bash
# security.sh BUILD_DIR SOURCE_DIR DOMAIN [DURATION_S]
#
# DDS Security end to end, over loopback, in realtime mode at 1 kHz:
#  1. a PKI from deploy/pki/make-pki.sh;
#  2. the default scenario (both manipulators starting at a sentinel
#     position) runs for 5 s as four processes on two-host.xml pinned to lo,
#     once without security and once with it — plant_sim and the
#     coordinator through deploy/cyclonedds/secure.xml, the nodes through
#     two-host.xml plus --security, so both ways are used and interoperate —
#     while a passive listener (an AF_PACKET socket on lo) records every UDP
#     payload on the domain's ports;
#  3. values known to be on the wire — the scenario hash every heartbeat
#     carries, the sentinel position as raw IEEE-754 bytes, the topic and
#     partition names as discovery serialises them — must all be found in
#     the unsecured capture (so the listener demonstrably sees the traffic)
#     and none of them in the secured one (where the handshake still shows
#     certificates and permissions documents, by design);
#  4. then, without the listener (it loads the host), the same pair of runs
#     for DURATION_S each, back to back: both must complete every tick and
#     meet the realtime deadline bar (<= 1 % misses, 5 % secured, on the
#     ticks the plant released on time, plus the machine's floor the plant
#     measured in the same run on each vCPU (deadline_bar.py); one retry; both as in realtime_default,
#     because a shared 2-vCPU VM sometimes wakes the plant late); their
#     latency p50/p99 are printed side by side: the cost of security.
# Exit 77 (ctest: skipped) without openssl or without permission for a raw
# socket (needs CAP_NET_RAW).
set -euo pipefail
build=$1 src=$2 domain=$3 duration=${4:-20}

# shellcheck source=lib.sh
. "$(dirname "${BASH_SOURCE[0]}")/lib.sh"
need openssl "openssl not found (apt-get install openssl)"
need python3 "python3 not found"

work=$(mktemp -d "${TMPDIR:-/tmp}/teleop-it-security.XXXXXX")
pids=()
# shellcheck disable=SC2317  # invoked by the trap
cleanup() {
  local rc=$?
  for p in "${pids[@]}"; do kill "$p" 2>/dev/null || true; done
  wait 2>/dev/null || true
  if [ "$rc" -ne 0 ] && [ "$rc" -ne 77 ]; then
    echo "--- security.sh failed (rc=$rc); logs:" >&2
    for f in "$work"/*/*.log; do [ -f "$f" ] && { echo "== $f" >&2; tail -n 8 "$f" >&2; }; done
  fi
  rm -rf "$work"
}
trap cleanup EXIT

# --- the passive listener -----------------------------------------------------
cat > "$work/capture.py" <<'PY'
# capture.py LO_PORT HI_PORT OUT: writes the payload of every UDP/IPv4 packet
# on lo with a source or destination port in [LO_PORT, HI_PORT] to OUT
# (4-byte little-endian length, then the payload), until SIGTERM.
import signal, socket, struct, sys
lo, hi, out = int(sys.argv[1]), int(sys.argv[2]), sys.argv[3]
try:
    s = socket.socket(socket.AF_PACKET, socket.SOCK_RAW, socket.htons(0x0003))
except PermissionError as e:
    print("no raw socket: %s" % e, flush=True)
    sys.exit(77)
try:
    s.setsockopt(socket.SOL_SOCKET, 33, 64 << 20)  # SO_RCVBUFFORCE
except OSError:
    s.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 64 << 20)
s.bind(("lo", 0))
s.settimeout(0.2)
stop = False
def on_term(*_):
    global stop
    stop = True
signal.signal(signal.SIGTERM, on_term)
n = 0
with open(out, "wb") as f:
    print("ready", flush=True)
    while not stop:
        try:
            pkt, addr = s.recvfrom(65535)
        except socket.timeout:
            continue
        if addr[2] == socket.PACKET_OUTGOING:  # lo shows each packet twice
            continue
        if len(pkt) < 14 + 20 + 8 or pkt[12:14] != b"\x08\x00":
            continue
        ihl = (pkt[14] & 0x0F) * 4
        if pkt[14 + 9] != 17:
            continue
        u = 14 + ihl
        sport, dport, ulen = struct.unpack("!HHH", pkt[u:u + 6])
        if lo <= sport <= hi or lo <= dport <= hi:
            payload = pkt[u + 8:u + ulen]
            f.write(struct.pack("<I", len(payload)) + payload)
            n += 1
with open(out + ".count", "w") as c:
    c.write(str(n))
PY

# --- PKI, scenario -------------------------------------------------------------
pki="$work/pki"
bash "$src/deploy/pki/make-pki.sh" "$pki" > "$work/make-pki.log" 2>&1 || { cat "$work/make-pki.log" >&2; fail "make-pki.sh"; }
sentinel=0.0123456789012345
scenario="$work/sentinel.yaml"
sed "s/initial_position_m: 0.0\$/initial_position_m: $sentinel/" "$src/scenarios/default.yaml" > "$scenario"
[ "$(grep -c "initial_position_m: $sentinel" "$scenario")" -eq 2 ] || fail "could not set the sentinel positions"
system_id=sectest
base=$((7400 + 250 * domain))

export TELEOP_DDS_INTERFACE=lo TELEOP_PEER_MASTER=127.0.0.1 TELEOP_PEER_SLAVE=127.0.0.1
two_host="$src/deploy/cyclonedds/two-host.xml"
secure_xml="$src/deploy/cyclonedds/secure.xml"

# run LABEL secure|plain SECONDS capture|nocapture: the four processes,
# with the passive listener around them if asked for.
run() {
  local label=$1 mode=$2 seconds=$3 capture=$4 dir="$work/$1" cap=
  mkdir -p "$dir"
  if [ "$capture" = capture ]; then
    python3 "$work/capture.py" "$base" $((base + 249)) "$dir/capture.bin" > "$dir/capture.out" 2>&1 &
    cap=$!
    pids+=("$cap")
    for _ in $(seq 100); do
      grep -q . "$dir/capture.out" 2>/dev/null && break
      sleep 0.05
    done
    if ! grep -q ready "$dir/capture.out"; then
      wait "$cap" 2>/dev/null && true
      skip "cannot capture on lo: $(cat "$dir/capture.out")"
    fi
  fi
  local common=("$scenario" --mode realtime --domain "$domain" --system-id "$system_id"
                --duration "$seconds" --startup-timeout 60)
  local procs=(plant_sim master_node slave_node function_coordinator)
  local run_pids=()
  for p in "${procs[@]}"; do
    local args=("${common[@]}" --report "$dir/$p.json")
    local env=()
    if [ "$mode" = plain ]; then
      args+=(--dds-config "$two_host")
    elif [ "$p" = plant_sim ] || [ "$p" = function_coordinator ]; then
      args+=(--dds-config "$secure_xml")
      env=(TELEOP_SECURITY_DIR="$pki" TELEOP_IDENTITY="$p")
    else
      args+=(--dds-config "$two_host" --security "$pki")
    fi
    env "${env[@]}" timeout $((seconds + 90)) "$build/$p/$p" "${args[@]}" > "$dir/$p.log" 2>&1 &
    run_pids+=($!)
  done
  local i=0 rc
  for p in "${procs[@]}"; do
    rc=0
    wait "${run_pids[$i]}" || rc=$?
    [ "$rc" -eq 0 ] || fail "$label: $p exited $rc"
    i=$((i + 1))
  done
  if [ -n "$cap" ]; then
    kill -TERM "$cap"
    wait "$cap" || true
    [ -f "$dir/capture.bin.count" ] || fail "$label: the capture did not finish"
  fi
}

# Checks what the capture of LABEL holds. expect=all|none.
inspect() {
  python3 - "$work/$1" "$2" "$sentinel" "$system_id" <<'PY'
import json, struct, sys
d, expect, sentinel, system_id = sys.argv[1], sys.argv[2], float(sys.argv[3]), sys.argv[4]
data = open(d + "/capture.bin", "rb").read()
packets = int(open(d + "/capture.bin.count").read())
report = json.load(open(d + "/plant_sim.json"))
def cdr_string(s):  # how discovery data carries a name: length, bytes, NUL
    b = s.encode() + b"\0"
    return struct.pack("<I", len(b)) + b
# Topic names as plain text are no secret: the handshake carries each
# identity's permissions document (which lists them) unencrypted, by design
# of DDS Security. What must not be readable is the discovery data naming
# the topics and partitions the endpoints actually use, and the samples.
needles = {
    "scenario hash (every heartbeat)": struct.pack("<Q", report["scenario_hash"]),
    "sentinel position %r (IEEE-754)" % sentinel: struct.pack("<d", sentinel),
    "topic name teleop/sensor (discovery)": cdr_string("teleop/sensor"),
    "topic name teleop/accel_cmd (discovery)": cdr_string("teleop/accel_cmd"),
    "partition teleop.%s (discovery)" % system_id: cdr_string("teleop." + system_id),
}
print("%s: %d UDP packets, %d bytes captured" % (d.rsplit("/", 1)[-1], packets, len(data)))
ok = packets >= 1000
if not ok:
    print("  FAIL too few packets: the listener did not see the run")
for what, b in needles.items():
    n = data.count(b)
    good = (n > 0) if expect == "all" else (n == 0)
    ok &= good
    print("  %s %-52s found %d times" % ("ok  " if good else "FAIL", what, n))
sys.exit(0 if ok else 1)
PY
}

# Prints LABEL's figures; fails (rc 1) if the run missed the deadline bar.
figures() {
  PYTHONDONTWRITEBYTECODE=1 PYTHONPATH="$src/tests/integration" python3 - "$work/$1" "$duration" <<'PY'
import json, sys
from deadline_bar import deadline_bar, describe
d, duration = sys.argv[1], float(sys.argv[2])  # the runs measured are $duration long
r = json.load(open(d + "/plant_sim.json"))
ticks = round(duration * 1000)
print("  %-7s ticks %d/%d, deadline misses %.4f on ticks released on time (in all %.4f, plant overruns %d), "
      "latency p50 %.1f us, p99 %.1f us, max %.1f us"
      % (d.rsplit("/", 1)[-1], r["ticks"], ticks, r["deadline_miss_on_time_fraction"], r["deadline_miss_fraction"],
         r.get("plant_overruns", -1), r["latency_p50_us"], r["latency_p99_us"], r["latency_max_us"]))
# Signing and encryption roughly double the per-hop cost (docs/deploy.md): on
# a shared 2-vCPU VM the secured p99 comes close to the 1 ms period, so a
# secured run is allowed 5 % misses where a plain one is allowed 1 %; the
# control quality with security on is checked separately below.
# The bar counts the ticks the plant released on time: a tick its own timer
# woke more than half a period late for is the machine's floor (measured by
# the plant in the same run), not the system's. The plant's timer cannot see
# the stalls of the other vCPU, which delay the nodes' hops on ticks it did
# release on time, so the floor's share on each vCPU is added to the bar, as
# in realtime_default (run.sh; tests/integration/deadline_bar.py).
allowed = 0.05 if d.rsplit("/", 1)[-1].startswith("secure") else 0.01
bar, floor, n = deadline_bar(allowed, r["plant_overruns"], r["ticks"], 4)
print("  %-7s bar %.4f (%s)" % ("", bar, describe(allowed, floor, n)))
sys.exit(0 if r["ticks"] == ticks and r["deadline_miss_on_time_fraction"] <= bar else 1)
PY
}

# What a passive listener sees (short runs: the listener itself loads the
# host, so the cost figures come from separate runs without it).
run plain_capture plain 5 capture
run secure_capture secure 5 capture
inspect plain_capture all || fail "the listener did not find the known values in the unsecured traffic"
inspect secure_capture none || fail "known values found in plaintext in the secured traffic"

# The cost, back to back on the same host, without the listener.
for attempt in 1 2; do
  run "plain$attempt" plain "$duration" nocapture
  run "secure$attempt" secure "$duration" nocapture
  echo "attempt $attempt (realtime, 1 kHz, ${duration} s each, back to back on this host):"
  good=1
  figures "plain$attempt" || good=0
  figures "secure$attempt" || good=0
  python3 - "$work/plain$attempt/plant_sim.json" "$work/secure$attempt/plant_sim.json" <<'PY'
import json, sys
a, b = (json.load(open(p)) for p in sys.argv[1:3])
print("  security cost: p50 %+.1f us (x%.2f), p99 %+.1f us (x%.2f)" % (
    b["latency_p50_us"] - a["latency_p50_us"], b["latency_p50_us"] / max(a["latency_p50_us"], 1e-9),
    b["latency_p99_us"] - a["latency_p99_us"], b["latency_p99_us"] / max(a["latency_p99_us"], 1e-9)))
PY
  if [ $good -eq 1 ]; then break; fi
  [ $attempt -eq 2 ] && fail "a run missed the deadline bar twice"
done

# Operator requests under security: only the operator identity may send
# them. A node's identity is refused by its own permissions (the request
# writer cannot be made); the operator's request is answered during the
# secured run below, and recorded.
ctl="$build/tools/teleop_ctl/teleop_ctl"
rc=0
"$ctl" --domain "$domain" --system-id "$system_id" --security "$pki" --identity master_node \
  --timeout 2 set force_sum.Kf 5 > "$work/ctl_node.out" 2>&1 || rc=$?
[ $rc -eq 4 ] || fail "a node identity sending an operator request: exit $rc, expected 4 (refused): $(cat "$work/ctl_node.out")"
echo "  a node identity may not send operator requests: $(grep -v 'multicast\|^[0-9.]* \[' "$work/ctl_node.out" | head -1)"

# The control quality with security on: the launcher (recorder included,
# identity "recorder") in realtime, against the control core's bars as
# realtime_default judges them (run.sh): the errors taken while the control
# is in charge (tests/integration/trace_check.py), against the scales of the
# in-process run (in a host stall's SAFE episode the arms move otherwise),
# one retry. The operator's request is sent in each attempt.
"$build/tools/teleop_sim/teleop_sim" "$scenario" --out "$work/sim" --duration "$duration" --no-plot -q \
  || fail "the in-process reference run failed"
for attempt in 1 2; do
  out="$work/secure_launch$attempt"
  "$ctl" --domain "$domain" --system-id "$system_id" --security "$pki" --timeout 60 \
    set force_sum.Kf 5 > "$work/ctl_operator.out" 2>&1 &
  ctl_pid=$!
  pids+=("$ctl_pid")
  "$build/tools/teleop_launch/teleop_launch" "$scenario" --out "$out" --mode realtime \
    --duration "$duration" --domain "$domain" --system-id "$system_id" --security "$pki" --no-plot -q \
    || fail "secured launcher run failed"
  wait "$ctl_pid" || fail "the operator's request was not accepted: $(cat "$work/ctl_operator.out")"
  grep -q '"request":"set force_sum.Kf 5"' "$out/events.jsonl" \
    || fail "the operator's request is not in events.jsonl"
  echo "  the operator's request: $(grep -v 'multicast\|^[0-9.]* \[' "$work/ctl_operator.out")"
  if PYTHONDONTWRITEBYTECODE=1 PYTHONPATH="$src/tests/integration" python3 - "$work/sim" "$out" "$attempt" "$scenario" <<'PY'
import json, re, sys
from trace_check import in_charge_errors
ls_dir, rt_dir, attempt, scenario = sys.argv[1:5]
ls = json.load(open(ls_dir + "/summary.json"))
r = json.load(open(rt_dir + "/summary.json"))
settle_s = float(re.search(r"^settle_s:\s*([0-9.eE+-]+)", open(scenario).read(), re.M).group(1))
err, left_out = in_charge_errors(rt_dir + "/trace.csv", r["period_s"], settle_s, rfob_in_charge=True)
ok = (r["finite"] and r["complete"] and left_out <= 0.5
      and err["position_error_rms_m"] <= 0.005 * ls["master_motion_p2p_m"]
      and err["force_error_rms_N"] <= 0.05 * ls["peak_contact_force_N"]
      and err["rfob_error_rms_N"] <= 0.05 * ls["peak_contact_force_N"])
print("  secured realtime run %s: in charge %.1f %% of the settled rows; position error %.3g m (%.3f %% of motion), "
      "force error %.3g N, RFOB error %.3g N (peak %.3g N; whole run %.3g m, %.3g N, %.3g N), misses %.4f -> %s"
      % (attempt, 100 * (1 - left_out), err["position_error_rms_m"],
         100 * err["position_error_rms_m"] / ls["master_motion_p2p_m"], err["force_error_rms_N"],
         err["rfob_error_rms_N"], ls["peak_contact_force_N"], r["position_error_rms_m"], r["force_error_rms_N"],
         r["rfob_error_rms_N"], r["deadline_miss_fraction"], "meets the bars" if ok else "MISSES the bars"))
sys.exit(0 if ok else 1)
PY
  then exit 0; fi
done
fail "the secured realtime run missed the control bars twice"
