#!/usr/bin/env bash
# Integration test cases: run.sh CASE DOMAIN BUILD_DIR SOURCE_DIR [ARGS...]
set -euo pipefail
case_name=$1 domain=$2 build=$3 src=$4
# Realtime cases depend on the host's scheduling (on a shared 2-vCPU VM the
# plant itself sometimes wakes late): each gets one retry, and says so.
if [[ "$case_name" == fault_* ]] && [ -z "${TELEOP_IT_ATTEMPT:-}" ]; then
  if TELEOP_IT_ATTEMPT=1 bash "$0" "$@"; then exit 0; fi
  echo "=== $case_name: attempt 1 failed; retrying once (realtime timing on a shared host)"
  TELEOP_IT_ATTEMPT=2 exec bash "$0" "$@"
fi
shift 4
sim="$build/tools/teleop_sim/teleop_sim"
launch="$build/tools/teleop_launch/teleop_launch"
scen="$src/scenarios"
work=$(mktemp -d "${TMPDIR:-/tmp}/teleop-it-$case_name.XXXXXX")
cleanup() {
  local rc=$?
  if [ $rc -ne 0 ]; then
    echo "--- $case_name failed (rc=$rc); logs:" >&2
    for f in $(find "$work" -name '*.log' 2>/dev/null); do echo "== $f" >&2; tail -n 15 "$f" >&2; done
  fi
  jobs -p | xargs -r kill 2>/dev/null || true
  rm -rf "$work"
}
trap cleanup EXIT

# shellcheck source=lib.sh
. "$(dirname "${BASH_SOURCE[0]}")/lib.sh"
json() { python3 -c "import json,sys; d=json.load(open(sys.argv[1])); print(d$2)" "$1"; }

# Lockstep over DDS vs in-process, byte for byte.
compare_lockstep() {  # scenario duration [extra launch args]
  local s=$1 d=$2
  shift 2
  "$sim" "$scen/$s.yaml" --out "$work/sim" --duration "$d" --no-plot -q --force
  "$launch" "$scen/$s.yaml" --out "$work/dds" --duration "$d" --domain "$domain" --no-plot -q --force "$@"
  cmp "$work/sim/trace.csv" "$work/dds/trace.csv" || fail "$s: lockstep trace differs from the in-process trace"
  if [ -e "$work/sim/events.jsonl" ]; then
    cmp "$work/sim/events.jsonl" "$work/dds/events.jsonl" || fail "$s: lockstep events.jsonl differs"
    echo "$s: $(wc -l < "$work/dds/events.jsonl") phase events identical"
  fi
  local rows
  rows=$(($(wc -l < "$work/dds/trace.csv") - 1))
  [ "$rows" -gt 100 ] || fail "$s: only $rows rows"
  [ "$(json "$work/dds/summary.json" "['mode']")" = lockstep ] || fail "mode not recorded"
  echo "$s: $rows ticks identical; lockstep $(json "$work/dds/summary.json" "['ticks_per_second']") ticks/s"
}

case "$case_name" in
  lockstep_mixed_drives)
    # The master on a local drive (its node simulates it and owns its site's
    # clock), the slave over DDS (plant_sim --manipulators slave): the same
    # trace as teleop_sim's, byte for byte.
    s="$src/tests/data/scenarios/mixed_drives.yaml"
    "$sim" "$s" --out "$work/sim" --duration 3 --no-plot -q
    "$launch" "$s" --out "$work/dds" --duration 3 --domain "$domain" --no-plot -q
    cmp "$work/sim/trace.csv" "$work/dds/trace.csv" || fail "mixed drives: lockstep trace differs"
    [ -e "$work/dds/logs/plant_sim.json" ] || fail "no plant_sim for the slave"
    # The master's truth comes from its node alone: had plant_sim simulated
    # it too, the recorder would have had two truths of every master tick.
    [ "$(json "$work/dds/logs/master_node.json" "['drive']")" = local ] || fail "master not on a local drive"
    [ "$(json "$work/dds/summary.json" "['recorder']['late_or_duplicate_samples']")" = 0 ] ||
      fail "the recorder saw duplicate truths (plant_sim simulated the master too)"
    echo "mixed drives: $(($(wc -l < "$work/dds/trace.csv") - 1)) ticks identical"
    ;;
  lockstep_delayed)
    # The link over DDS: the master's site (function_coordinator,
    # master_node, its plant_sim, the recorder) on one domain, the slave's
    # (slave_node, its plant_sim) on the next, teleop_link between them.
    # In lockstep the bridge delivers each sample on the tick its fate says
    # (control::link_fate, the same seed): the trace equals teleop_sim's
    # byte for byte, and the bridge's counters equal the in-process link's.
    #  1. default_delayed.yaml (25 ms one way, 10 % jitter, 1 % loss, TDPA);
    #  2. a 300 ms spike (tests/data/scenarios/link_spike.yaml): the HOLD
    #     and the re-engagement across the processes;
    #  3. default.yaml with --link (every process and teleop_sim take it);
    #  4. default_delayed.yaml on local drives (each node its site's clock).
    check_link() {  # LABEL SCENARIO DURATION [ARGS...]
      local label=$1 scenario=$2 d=$3
      shift 3
      "$sim" "$scenario" --out "$work/sim_$label" --duration "$d" --no-plot -q "$@"
      "$launch" "$scenario" --out "$work/dds_$label" --duration "$d" --domain "$domain" --no-plot -q "$@" \
        || fail "$label: the lockstep run through teleop_link failed"
      [ -e "$work/dds_$label/logs/teleop_link.json" ] || fail "$label: no teleop_link report"
      cmp "$work/sim_$label/trace.csv" "$work/dds_$label/trace.csv" \
        || fail "$label: the lockstep trace through teleop_link differs from teleop_sim's"
      python3 - "$work/sim_$label/summary.json" "$work/dds_$label/logs/teleop_link.json" "$label" <<'PY' || fail "$label: the bridge's counters"
import json, sys
sim = json.load(open(sys.argv[1]))["link_samples"]
bridge = json.load(open(sys.argv[2]))
label = sys.argv[3]
# Summed over the manipulators across the link (teleop_sim's by trace
# suffix, the bridge's by stream), per direction.
keys = ("sent", "lost", "late", "superseded", "delivered")
good = len(bridge["remote_manipulators"]) == len(sim) > 0
for kind in ("state", "command"):
    mine = [st for st in bridge["streams"] if st.get("remote") and st["kind"] == kind]
    total = {k: sum(st["link_queue"][k] for st in mine) for k in keys}
    ref = {k: sum(m[kind + "s"][k] for m in sim.values()) for k in keys}
    rejected = sum(st["counters"]["rejected"] for st in mine)
    good &= total == ref and rejected == 0
    print("%s: %ss %s %s teleop_sim's; rejected %d" % (label, kind, ", ".join(
        "%s %d" % (k, total[k]) for k in keys), "==" if total == ref else "!=", rejected))
sys.exit(0 if good else 1)
PY
      echo "$label: $(($(wc -l < "$work/dds_$label/trace.csv") - 1)) ticks identical through teleop_link"
    }
    check_link delayed "$scen/default_delayed.yaml" 3
    check_link spike "$src/tests/data/scenarios/link_spike.yaml" 2.5
    python3 - "$work/dds_spike/trace.csv" <<'PY' || fail "spike: no HOLD in the trace"
import csv, sys
rows = list(csv.DictReader(open(sys.argv[1])))
held = [float(r["t"]) for r in rows if r["delay_hold"] == "1"]
assert held, "the spike never made the system HOLD"
print("spike: HOLD from %.3f s to %.3f s (%d ticks)" % (held[0], held[-1], len(held)))
PY
    check_link flag "$scen/default.yaml" 2 --link delay_s=0.01,jitter_s=0.002,loss=0.02,seed=7
    "$launch" "$scen/default_delayed.yaml" --out "$work/dds_local" --duration 3 --domain "$domain" \
      --no-plot -q --drive local || fail "local drives: the lockstep run through teleop_link failed"
    cmp "$work/sim_delayed/trace.csv" "$work/dds_local/trace.csv" \
      || fail "local drives: the lockstep trace through teleop_link differs from teleop_sim's"
    echo "local drives: 3000 ticks identical through teleop_link"
    ;;
  lockstep_*)
    compare_lockstep "$@"
    ;;
  operator_requests)
    # teleop_ctl requests during a lockstep run (to the clutch phase and
    # back, a gain, a scale, and requests that must be refused), then
    # teleop_sim --events replays the run's events.jsonl: the same trace,
    # byte for byte, and the same events.
    ctl="$build/tools/teleop_ctl/teleop_ctl"
    "$ctl" --help > /dev/null || fail "teleop_ctl --help"
    c=(--domain "$domain" --timeout 60)
    # Phase requests, which hold whatever order they arrive in (a clutch
    # release is checked against the clutch at its tick, so it must come
    # after the clutch: CoordinatorLoop's unit test covers that order).
    "$ctl" "${c[@]}" --at-tick 5000 phase clutch > "$work/ctl1" 2>&1 &
    p1=$!
    "$ctl" "${c[@]}" --at-tick 7000 phase released > "$work/ctl2" 2>&1 &
    p2=$!
    "$ctl" "${c[@]}" --at-tick 8000 set position_difference.C 30 > "$work/ctl3" 2>&1 &
    p3=$!
    "$ctl" "${c[@]}" --at-tick 8200 set 'force_sum.coefficients[1]' 2 > "$work/ctl6" 2>&1 &
    p6=$!
    "$ctl" "${c[@]}" set position_difference.C -1 > "$work/ctl4" 2>&1 &
    p4=$!
    "$ctl" "${c[@]}" phase nowhere > "$work/ctl5" 2>&1 &
    p5=$!
    # Up and waiting before the run starts; the first request's tick is
    # well into the run, so a slow discovery on a loaded machine still
    # makes it.
    sleep 0.5
    "$launch" "$scen/clutch.yaml" --out "$work/dds" --duration 10 --domain "$domain" --no-plot -q \
      || fail "the lockstep run failed"
    for p in $p1 $p2 $p3 $p6; do wait "$p" || fail "an accepted request exited $? ($(cat "$work"/ctl[1236]))"; done
    rc=0; wait $p4 || rc=$?
    [ $rc -eq 1 ] || fail "an out-of-bounds gain: exit $rc, expected 1 (rejected)"
    grep -q "rejected: value out of bounds" "$work/ctl4" || fail "no reason given: $(cat "$work/ctl4")"
    rc=0; wait $p5 || rc=$?
    [ $rc -eq 1 ] || fail "an unknown phase: exit $rc, expected 1"
    grep -q "rejected: no phase 'nowhere'" "$work/ctl5" || fail "no reason given: $(cat "$work/ctl5")"
    cat "$work"/ctl[1-6] | grep -v multicast
    [ "$(grep -c '"event":"request"' "$work/dds/events.jsonl")" -eq 4 ] \
      || fail "expected the 4 accepted requests in events.jsonl: $(cat "$work/dds/events.jsonl")"
    "$sim" "$scen/clutch.yaml" --out "$work/sim" --duration 10 --events "$work/dds/events.jsonl" --no-plot -q
    cmp "$work/sim/trace.csv" "$work/dds/trace.csv" || fail "the replayed run differs from the lockstep run"
    cmp "$work/sim/events.jsonl" "$work/dds/events.jsonl" || fail "the replayed events differ"
    "$sim" "$scen/clutch.yaml" --out "$work/plain" --duration 10 --no-plot -q
    if cmp -s "$work/plain/trace.csv" "$work/dds/trace.csv"; then fail "the requests changed nothing"; fi
    echo "operator requests: applied at their ticks, refused with reasons, replayed bit for bit"
    ;;
  startup_order)
    # Processes started in a shuffled order, 400 ms apart: same trace.
    compare_lockstep default 2 --start-order shuffle --start-delay-ms 400
    compare_lockstep default 2 --start-order function_coordinator,slave_node,master_node,plant_sim --start-delay-ms 300
    ;;
  two_systems)
    # Two systems on one domain with different system ids, at the same time.
    "$sim" "$scen/default.yaml" --out "$work/sim_a" --duration 3 --no-plot -q
    "$sim" "$scen/thesis_position_control.yaml" --out "$work/sim_b" --duration 3 --no-plot -q
    "$launch" "$scen/default.yaml" --out "$work/a" --duration 3 --domain "$domain" --system-id alpha --no-plot -q &
    pa=$!
    "$launch" "$scen/thesis_position_control.yaml" --out "$work/b" --duration 3 --domain "$domain" --system-id beta --no-plot -q &
    pb=$!
    wait $pa || fail "system alpha failed"
    wait $pb || fail "system beta failed"
    cmp "$work/sim_a/trace.csv" "$work/a/trace.csv" || fail "system alpha was disturbed"
    cmp "$work/sim_b/trace.csv" "$work/b/trace.csv" || fail "system beta was disturbed"
    echo "two systems on domain $domain: both identical to their in-process runs"
    ;;
  drive_errors)
    # Bad drives exit 2 naming the key (or the option), before any process runs.
    sed 's/^    brake_damping_Ns_per_m: 5.0  # as the master.s/&\n    drive: canbus/' "$scen/default.yaml" > "$work/unknown.yaml"
    grep -q "drive: canbus" "$work/unknown.yaml" || fail "test scenario not made"
    o=(--out "$work/o" --no-plot -q --domain "$domain" --duration 0.1)
    expect2 "manipulators[1].drive: unknown drive 'canbus' (this executable knows: dds, local)" \
      "$sim" "$work/unknown.yaml" --out "$work/o" --no-plot -q
    expect2 "manipulators[1].drive: unknown drive 'canbus'" "$launch" "$work/unknown.yaml" "${o[@]}"
    expect2 "--drive: unknown drive 'canbus'" "$launch" "$scen/default.yaml" "${o[@]}" --drive canbus
    expect2 "--drive: a local drive simulates 'motor_1' on its own, but the scenario's load couples" \
      "$launch" "$scen/thesis_grasp.yaml" "${o[@]}" --drive local
    expect2 "--drive: a local drive simulates" \
      "$launch" "$scen/pantograph_bilateral.yaml" "${o[@]}" --drive local
    expect2 "--drive: a local drive simulates 'motor_1' on its own" \
      "$build/master_node/master_node" "$scen/thesis_grasp.yaml" --domain "$domain" --drive local
    expect2 "--drive-arg: the dds drive takes no arguments" \
      "$build/master_node/master_node" "$scen/default.yaml" --domain "$domain" --drive-arg x=1
    sed 's/^    drive: local$/    drive: local/; 0,/^    drive: local$/s//    drive: example/' "$scen/local_drives.yaml" > "$work/example.yaml"
    expect2 "manipulators[0].drive: unknown drive 'example'" "$launch" "$work/example.yaml" "${o[@]}"
    ;;
  link_errors)
    # A link's bad input exits 2 naming the key or the option, leaving no
    # output behind.
    so=(--out "$work/o" --no-plot -q --duration 0.1)
    expect2 "--link: <scenario>: link.states.delay_s: expected a number >= 0, got -1" \
      "$sim" "$scen/default.yaml" "${so[@]}" --link delay_s=-1
    expect2 "--link: jitter_s: expected a number, got 'nan'" \
      "$sim" "$scen/default.yaml" "${so[@]}" --link jitter_s=nan
    expect2 "--link: <scenario>: link.states.jitter_s: expected a finite number >= 0, got nan" \
      "$sim" "$scen/default.yaml" "${so[@]}" --link jitter_s=.nan
    expect2 "--link: <scenario>: link.states.loss: expected a number >= 0 and < 1, got 1" \
      "$sim" "$scen/default.yaml" "${so[@]}" --link loss=1
    expect2 "--link: unknown key 'rtt'" "$sim" "$scen/default.yaml" "${so[@]}" --link rtt=0.1
    expect2 "--delay-compensation: <scenario>: delay_compensation: tdpa needs a link" \
      "$sim" "$scen/default.yaml" "${so[@]}" --delay-compensation tdpa
    sed 's/^  between: .*$/  between: [[function_coordinator, master_node], [slave_node, robot_node]]/' \
      "$scen/default_delayed.yaml" > "$work/unknown.yaml"
    expect2 "link.between[1][1]: unknown process 'robot_node'" "$sim" "$work/unknown.yaml" "${so[@]}"
    [ ! -e "$work/o" ] || fail "a refused run left $work/o behind"
    # Over DDS: the two sites need two domains; every process takes --link
    # and refuses a bad one as teleop_sim does; in realtime a node must be
    # on the coordinator's site (its ticks clock the coordinator); one
    # coordinator only.
    expect2 "--remote-domain: the link's two sites need two DDS domains (both are $domain)" \
      "$launch" "$scen/default_delayed.yaml" "${so[@]}" --domain "$domain" --remote-domain "$domain"
    for p in plant_sim master_node slave_node function_coordinator; do
      expect2 "--link: <scenario>: link.states.loss: expected a number >= 0 and < 1, got 1" \
        "$build/$p/$p" "$scen/default.yaml" --domain "$domain" --link loss=1
    done
    expect2 "--link: unknown key 'rtt'" \
      "$build/tools/teleop_record/teleop_record" "$scen/default.yaml" --out "$work/o" \
      --domain "$domain" --link rtt=1
    [ ! -e "$work/o" ] || fail "a refused recorder left $work/o behind"
    sed 's/^  between: .*$/  between: [[function_coordinator], [master_node, slave_node, plant_sim]]/' \
      "$scen/default_delayed.yaml" > "$work/far.yaml"
    expect2 "link.between: in realtime the coordinator's site needs a node" \
      "$launch" "$work/far.yaml" "${so[@]}" --domain "$domain" --mode realtime
    expect2 "--standby-coordinator with a link" \
      "$launch" "$scen/default_delayed.yaml" "${so[@]}" --domain "$domain" --mode realtime \
      --standby-coordinator
    [ ! -e "$work/o" ] || fail "a refused run left $work/o behind"
    # And it runs in process: the bars of docs/control.md at 25 ms.
    "$sim" "$scen/default_delayed.yaml" --out "$work/ok" --no-plot -q
    python3 - "$work/ok/summary.json" <<'PY'
import json, sys
s = json.load(open(sys.argv[1]))
l = s["link"]
ok = (s["finite"] and s["position_error_rms_m"] <= 0.1 * s["master_motion_p2p_m"]
      and min(m["min_energy_J"] for m in l["manipulators"].values()) >= -1e-3
      and all(m["safe_ticks"] == 0 for m in l["manipulators"].values()))
print("default_delayed in process: position error %.3g m of %.3g m motion, lowest port energy %.3g J -> %s"
      % (s["position_error_rms_m"], s["master_motion_p2p_m"],
         min(m["min_energy_J"] for m in l["manipulators"].values()), "ok" if ok else "FAIL"))
sys.exit(0 if ok else 1)
PY
    ;;
  link_bridge_errors)
    # teleop_link's bad input exits 2 with one line; alone, it gives up
    # after the startup timeout (1) or stops on SIGINT (130), with its report.
    link="$build/tools/teleop_link/teleop_link"
    d=$scen/default_delayed.yaml
    loopback_config "$src" "$domain" "$work/a.xml"
    loopback_config "$src" "$((domain + 1))" "$work/b.xml"
    lo=(--dds-config "$work/a.xml" --remote-dds-config "$work/b.xml" --rt-priority 0)
    expect2 "the bridge's two domains are the same ($domain): the sites would be one" \
      "$link" "$d" --domain "$domain" --remote-domain "$domain"
    expect2 "the scenario has no link: add a \`link:\` section or give --link" \
      "$link" "$scen/default.yaml" --domain "$domain" --remote-domain "$((domain + 1))"
    expect2 "--security: the bridge does not support DDS Security yet" \
      "$link" "$d" --domain "$domain" --remote-domain "$((domain + 1))" --security "$work"
    expect2 "--link: <scenario>: link.states.loss: expected a number >= 0 and < 1, got 1" \
      "$link" "$d" --domain "$domain" --remote-domain "$((domain + 1))" --link loss=1
    expect2 "--remote-domain is required" "$link" "$d" --domain "$domain"
    set +e
    "$link" "$d" --domain "$domain" --remote-domain "$((domain + 1))" "${lo[@]}" --mode realtime \
      --startup-timeout 0.3 --report "$work/timeout.json" > "$work/timeout.log" 2>&1
    rc=$?
    set -e
    [ $rc -eq 1 ] || { cat "$work/timeout.log"; fail "alone: exit $rc, expected 1"; }
    grep -qF "no heartbeat within 0.3 s from either site" "$work/timeout.log" \
      || fail "no startup-timeout message"
    [ "$(json "$work/timeout.json" "['remote_manipulators']")" = "['slave']" ] || fail "report"
    echo "ok: alone it gives up after --startup-timeout"
    "$link" "$d" --domain "$domain" --remote-domain "$((domain + 1))" "${lo[@]}" \
      --report "$work/int.json" > "$work/int.log" 2>&1 &
    pid=$!
    for _ in $(seq 100); do grep -q "bridging" "$work/int.log" && break; sleep 0.02; done
    kill -INT "$pid"
    set +e
    wait "$pid"
    rc=$?
    set -e
    [ $rc -eq 130 ] || { cat "$work/int.log"; fail "SIGINT: exit $rc, expected 130"; }
    [ "$(json "$work/int.json" "['mode']")" = "lockstep" ] || fail "no report after SIGINT"
    echo "ok: SIGINT stops it (130) with its report"
    ;;
  scenario_mismatch)
    # A node started with a different scenario refuses to run, naming both hashes.
    cp "$scen/default.yaml" "$work/other.yaml"
    sed -i 's/amplitude_m: 0.05/amplitude_m: 0.04/' "$work/other.yaml"
    "$launch" --help >/dev/null
    cfg="$work/cyclonedds.xml"
    sed "s/id=\"any\"/id=\"$domain\"/" "$src/deploy/cyclonedds/loopback.xml" > "$cfg"
    common=(--domain "$domain" --dds-config "$cfg" --startup-timeout 20)
    "$build/plant_sim/plant_sim" "$scen/default.yaml" "${common[@]}" > "$work/plant.log" 2>&1 &
    pp=$!
    set +e
    timeout 30 "$build/master_node/master_node" "$work/other.yaml" "${common[@]}" > "$work/node.log" 2>&1
    rc=$?
    set -e
    kill $pp 2>/dev/null || true
    wait $pp 2>/dev/null || true
    [ $rc -eq 2 ] || fail "master_node exited $rc, expected 2"
    grep -q "different scenario" "$work/node.log" || fail "no mismatch message"
    h1=$(python3 -c "
import sys
def fnv(b):
    h=0xcbf29ce484222325
    for c in b: h=((h^c)*0x100000001b3)&0xffffffffffffffff
    return h
print('%016x %016x'%(fnv(open(sys.argv[1],'rb').read()),fnv(open(sys.argv[2],'rb').read())))" "$scen/default.yaml" "$work/other.yaml")
    for h in $h1; do grep -q "$h" "$work/node.log" || fail "hash $h not named"; done
    grep -m1 "different scenario" "$work/node.log"
    ;;
  inner_period_refused)
    # An inner loop (inner_period_s < period_s) runs in process, and
    # distributed in the nodes of local drives; with a dds drive every
    # distributed process refuses it before touching DDS: exit 2, naming the key.
    s="$work/inner_dds.yaml"
    grep -v '^    drive: local$' "$scen/bilateral_inner_loop.yaml" > "$s"
    ! grep -q "drive:" "$s" || fail "the dds copy still has a drive"
    "$sim" "$s" --out "$work/sim" --duration 0.2 --no-plot -q
    [ "$(($(wc -l < "$work/sim/trace.csv") - 1))" -eq 200 ] || fail "teleop_sim: not 200 rows"
    common=(--domain "$domain" --startup-timeout 5)
    for exe in plant_sim/plant_sim master_node/master_node slave_node/slave_node \
               function_coordinator/function_coordinator; do
      set +e
      timeout 30 "$build/$exe" "$s" "${common[@]}" > "$work/p.log" 2>&1
      rc=$?
      set -e
      [ $rc -eq 2 ] || fail "$exe exited $rc, expected 2"
      grep -q "inner_period_s: 1e-04 s is 10 inner steps per period_s (0.001 s), but manipulators\[0\] has a dds drive" "$work/p.log" ||
        { cat "$work/p.log"; fail "$exe: no inner_period_s message"; }
    done
    # A node told to run a dds drive on the file's local ones refuses too.
    set +e
    timeout 30 "$build/slave_node/slave_node" "$scen/bilateral_inner_loop.yaml" "${common[@]}" \
      --drive dds > "$work/p.log" 2>&1
    rc=$?
    set -e
    [ $rc -eq 2 ] || fail "slave_node --drive dds exited $rc, expected 2"
    grep -q "inner_period_s: .*manipulators\[1\] has a dds drive" "$work/p.log" ||
      { cat "$work/p.log"; fail "slave_node --drive dds: no inner_period_s message"; }
    for run in "$s" "$scen/bilateral_inner_loop.yaml --drive dds"; do
      set +e
      # shellcheck disable=SC2086
      timeout 30 "$launch" $run --out "$work/dds" --domain "$domain" --no-plot -q > "$work/l.log" 2>&1
      rc=$?
      set -e
      [ $rc -eq 2 ] || fail "teleop_launch $run exited $rc, expected 2"
      grep -q "inner_period_s:" "$work/l.log" || fail "teleop_launch: no inner_period_s message"
      [ ! -e "$work/dds/trace.csv" ] || fail "teleop_launch wrote a trace"
    done
    echo "inner_period_s with dds drives refused by plant_sim, the nodes, the coordinator and teleop_launch"
    ;;
  bad_samples)
    # Invalid samples from a foreign participant are dropped and counted; the
    # run is still identical to the in-process one.
    "$sim" "$scen/default.yaml" --out "$work/sim" --duration 3 --no-plot -q
    cfg="$work/cyclonedds.xml"
    sed "s/id=\"any\"/id=\"$domain\"/" "$src/deploy/cyclonedds/loopback.xml" > "$cfg"
    "$build/tests/integration/inject_bad_samples" "$scen/default.yaml" --domain "$domain" --dds-config "$cfg" --for 20 > "$work/inject.log" 2>&1 &
    pi=$!
    "$launch" "$scen/default.yaml" --out "$work/dds" --duration 3 --domain "$domain" --no-plot -q
    kill $pi 2>/dev/null || true
    cmp "$work/sim/trace.csv" "$work/dds/trace.csv" || fail "invalid samples changed the run"
    rej=$(json "$work/dds/summary.json" "['rejected_samples']")
    [ "$rej" -gt 0 ] || fail "no rejected samples counted"
    echo "trace unchanged; $rej invalid samples rejected"
    ;;
  realtime_pantograph_bilateral)
    # Two pantographs, four joint nodes, at 1 kHz in realtime: the chapter-4
    # bars in task space (position error rms <= 0.5 % of the master tip's
    # motion, force error rms <= 5 % of the peak contact force, the scales
    # from the in-process run), taken while the control is in charge as in
    # realtime_default (tests/integration/trace_check.py task_space_errors),
    # and the deadline misses on ticks released on time against 1 % plus
    # the machine's floor in the same run, as realtime_default judges them:
    # six processes and two MuJoCo models (about 100 us of plant per model
    # and tick) share the two vCPUs, and the plant's own timer wakes late on
    # a share of the ticks (plant_overruns; docs/performance.md). One retry.
    s="$scen/pantograph_bilateral.yaml"
    # The reference figures in process (lockstep_pantograph_bilateral holds
    # lockstep to it byte for byte).
    "$sim" "$s" --out "$work/ls" --duration 3 --no-plot -q
    for attempt in 1 2; do
      "$launch" "$s" --out "$work/rt$attempt" --duration 3 --domain "$domain" --mode realtime --no-plot -q
      if PYTHONDONTWRITEBYTECODE=1 PYTHONPATH="$src/tests/integration" python3 - "$work/ls" "$work/rt$attempt" "$attempt" <<'PY'
import json, sys
from deadline_bar import deadline_bar, describe
from trace_check import task_space_errors
ls_dir, rt_dir, attempt = sys.argv[1:4]
ls = json.load(open(ls_dir + "/summary.json"))
rt = json.load(open(rt_dir + "/summary.json"))
plant = json.load(open(rt_dir + "/logs/plant_sim.json"))
settle_s, period_s = 0.5, rt["period_s"]
err, left_out = task_space_errors(rt_dir + "/trace.csv", period_s, settle_s, "master", "slave", 0.05)
print("attempt", attempt)
good = True
def check(ok, what):
    global good
    good &= bool(ok)
    print(("  ok   " if ok else "  FAIL ") + what)
check(rt["finite"] and rt["singular_ticks"] == 0, "finite, no singular tick")
check(left_out <= 0.5, "control in charge for %.1f %% of the settled rows" % (100 * (1 - left_out)))
for k, share, ref, unit, f in (("position_error_rms_m", 0.005, "master_motion_p2p_m", "um", 1e6),
                               ("force_error_rms_N", 0.05, "peak_contact_force_N", "mN", 1e3)):
    check(err[k] <= share * ls[ref], "%s %.4g %s <= %g %% of %s %.4g (in process %.4g %s, whole run %.4g)"
          % (k, f * err[k], unit, 100 * share, ref, ls[ref], f * ls[k], unit, f * rt[k]))
# Six processes on the tick's path (tests/integration/deadline_bar.py).
bar, floor, n = deadline_bar(0.01, plant["plant_overruns"], rt["ticks"], 6)
check(rt["deadline_miss_on_time_fraction"] <= bar,
      "deadline misses on ticks released on time %.2f %% <= %s (in all %.2f %%; "
      "plant overruns %d, skipped %d of %d)"
      % (100 * rt["deadline_miss_on_time_fraction"], describe(0.01, floor, n), 100 * rt["deadline_miss_fraction"],
         plant["plant_overruns"], plant["skipped_ticks"], rt["ticks"]))
print("  latency p50 %.0f us, p99 %.0f us; no fresh command %d ticks"
      % (rt["latency_p50_us"], rt["latency_p99_us"], rt["no_fresh_command_ticks"]))
sys.exit(0 if good else 1)
PY
      then exit 0; fi
    done
    fail "the task-space bars were not met in realtime (twice)"
    ;;
  realtime_delayed)
    # default_delayed.yaml in realtime through teleop_link (the slave's site
    # on domain+1), 10 s, against teleop_sim's run of the same link and
    # seed (a sample's fate depends on its tick only, so the two runs lose
    # and delay the same samples; realtime holds each for its delay_s on
    # the clock instead of rounding to ticks). Bars:
    #  - the issue's at 25 ms with TDPA: the position error <= 10 % of the
    #    master's motion and no port's observed energy below -1 mJ; the
    #    force error <= 1.5 x the in-process run's (at 25 ms it is 5 % of
    #    the peak contact force there already); taken while the control is
    #    in charge, as realtime_default;
    #  - the delays each end measured (the trace's rx_delay columns: the
    #    delivered samples): the two directions' mean median within one
    #    tick of the in-process run's plus half a tick (realtime takes a
    #    sample at the first tick after it arrived, the in-process run
    #    rounds the delay to the nearest), their half difference (the offset
    #    between the sites' ticks) within 3 jitter_s + a tick; and the
    #    bridge held the heartbeats (none superseded) for the link's
    #    delay_s within one tick at the median;
    #  - deadline misses on ticks released on time <= 1 % + the floor
    #    (deadline_bar.py), as realtime_default.
    # One retry; both attempts' figures are printed.
    "$sim" "$scen/default_delayed.yaml" --out "$work/sim" --duration 10 --no-plot -q
    for attempt in 1 2; do
      "$launch" "$scen/default_delayed.yaml" --out "$work/rt$attempt" --duration 10 --domain "$domain" \
        --mode realtime --no-plot -q || { echo "attempt $attempt: teleop_launch failed"; continue; }
      if PYTHONDONTWRITEBYTECODE=1 PYTHONPATH="$src/tests/integration" python3 - "$work/sim" "$work/rt$attempt" "$attempt" <<'PY'
import glob, json, sys
from deadline_bar import deadline_bar, describe
from link_check import delay_checks
from trace_check import in_charge_errors
sim_dir, rt_dir, attempt = sys.argv[1:4]
sim = json.load(open(sim_dir + "/summary.json"))
rt = json.load(open(rt_dir + "/summary.json"))
bridge = json.load(open(rt_dir + "/logs/teleop_link.json"))
period = rt["period_s"]
print("attempt", attempt)
good = True
def check(ok, what):
    global good
    good &= bool(ok)
    print(("  ok   " if ok else "  FAIL ") + what)
check(rt["finite"] and rt["complete"], "finite and complete")
err, left_out = in_charge_errors(rt_dir + "/trace.csv", period, 2.0, rfob_in_charge=True)
check(left_out <= 0.5, "control in charge for %.1f %% of the settled rows" % (100 * (1 - left_out)))
check(err["position_error_rms_m"] <= 0.1 * sim["master_motion_p2p_m"],
      "position error %.1f um <= 10 %% of the master's motion %.1f mm (in process %.1f um)"
      % (1e6 * err["position_error_rms_m"], 1e3 * sim["master_motion_p2p_m"], 1e6 * sim["position_error_rms_m"]))
check(err["force_error_rms_N"] <= 1.5 * sim["force_error_rms_N"],
      "force error %.4f N <= 1.5 x in process %.4f N (peak contact force %.3f N)"
      % (err["force_error_rms_N"], sim["force_error_rms_N"], sim["peak_contact_force_N"]))
low = min(m["min_energy_J"] for m in rt["link"]["manipulators"].values())
check(low >= -1e-3, "lowest observed port energy %.3g J >= -1 mJ" % low)
for ok, text in delay_checks(rt, sim, bridge["link"]["states"]["jitter_s"], period):
    check(ok, text)
beats = [st["counters"] for st in bridge["streams"] if st["kind"] == "heartbeat"]
hold = sorted(c["hold_us"]["p50_us"] for c in beats)
delay = bridge["link"]["states"]["delay_s"]
check(beats and abs(1e-6 * hold[len(hold) // 2] - delay) <= period,
      "the bridge held the heartbeats %.2f ms at the median (of %d streams), the link's delay %.1f ms"
      % (1e-3 * hold[len(hold) // 2], len(hold), 1e3 * delay))
late = max(st["counters"]["lateness_us"]["p99_us"] for st in bridge["streams"] if "lateness_us" in st["counters"])
print("  info the bridge's release lateness p99 %.0f us at the worst stream" % late)
clocks = [json.load(open(f)) for f in sorted(glob.glob(rt_dir + "/logs/plant_sim*.json"))]
overruns = max(c["plant_overruns"] for c in clocks)
bar, floor, n = deadline_bar(0.01, overruns, rt["ticks"], 4)
check(rt["deadline_miss_on_time_fraction"] <= bar,
      "deadline misses on ticks released on time %.3f %% <= %s"
      % (100 * rt["deadline_miss_on_time_fraction"], describe(0.01, floor, n)))
sys.exit(0 if good else 1)
PY
      then break; fi
      [ "$attempt" = 2 ] && fail "the realtime run through teleop_link missed the bars twice"
    done
    # On local drives (each node releases its own site's ticks; the slave's
    # acts with its sensor sample): every tick recorded, the position bar.
    for attempt in 1 2; do
      "$launch" "$scen/default_delayed.yaml" --out "$work/local$attempt" --duration 4 --domain "$domain" \
        --mode realtime --drive local --no-plot -q || { echo "local drives, attempt $attempt: teleop_launch failed"; continue; }
      if python3 - "$work/local$attempt/summary.json" <<'PY'
import json, sys
s = json.load(open(sys.argv[1]))
ok = s["complete"] and s["finite"] and s["position_error_rms_m"] <= 0.1 * s["master_motion_p2p_m"]
print("local drives: %s; position error %.1f um of %.1f mm motion -> %s"
      % ("complete" if s["complete"] else "incomplete", 1e6 * s["position_error_rms_m"], 1e3 * s["master_motion_p2p_m"],
         "ok" if ok else "FAIL"))
sys.exit(0 if ok else 1)
PY
      then exit 0; fi
    done
    fail "the realtime run on local drives through teleop_link missed its bar twice"
    ;;
  realtime_default|realtime_local_drives|realtime_inner_loop)
    # Realtime at 1 kHz meets the quality bars with at most 1 % deadline
    # misses beyond the machine's floor (the errors against lockstep's are
    # printed). The figures depend on the
    # host's scheduling (on a shared 2-vCPU VM the host stops the VM for
    # milliseconds to 100+ ms at times), so each is judged against what the
    # machine allowed in the same run:
    #  - the errors are taken while the control is in charge
    #    (tests/integration/trace_check.py, as two_host.sh): a stall longer
    #    than hold_after_s rightly makes the nodes HOLD or go SAFE, and those
    #    rows and the 0.25 s after are left out, at most half of the settled
    #    rows; the share and the time left out are printed with the whole-run
    #    figures;
    #  - misses are counted on the ticks the plant released on time. The
    #    machine's floor is what the plant's own SCHED_FIFO timer measures
    #    in the same run, as cyclictest would: the ticks it woke more than
    #    half a period late for (plant_overruns; those past the deadline are
    #    skipped). A host that takes ticks from the plant's vCPU takes them
    #    from the other one too, where the nodes and the coordinator run and
    #    the plant cannot see it, and those ticks miss although the plant
    #    released them on time: the bar is 1 % plus the floor's share on
    #    each vCPU (tests/integration/deadline_bar.py).
    # One retry is allowed; both attempts' figures are printed.
    # realtime_local_drives: the same with local drives (two nodes, each
    # releasing its own site's ticks, and the coordinator: two hops a tick),
    # judged against the worse site's floor.
    # realtime_inner_loop: bilateral_inner_loop.yaml (local drives, a 0.1 ms
    # inner loop in each node) for 8 s against its lockstep run.
    rs=default rd=20
    [ "$case_name" = realtime_local_drives ] && rs=local_drives rd=10
    [ "$case_name" = realtime_inner_loop ] && rs=bilateral_inner_loop rd=8
    "$launch" "$scen/$rs.yaml" --out "$work/ls" --duration "$rd" --domain "$domain" --no-plot -q
    for attempt in 1 2; do
      "$launch" "$scen/$rs.yaml" --out "$work/rt$attempt" --duration "$rd" --domain "$domain" --mode realtime --no-plot -q
      if PYTHONDONTWRITEBYTECODE=1 PYTHONPATH="$src/tests/integration" python3 - "$work/ls" "$work/rt$attempt" "$attempt" "$scen/$rs.yaml" <<'PY'
import glob, json, re, sys
from deadline_bar import deadline_bar, describe
from trace_check import RECOVERY_S, in_charge_errors
ls_dir, rt_dir, attempt, scenario = sys.argv[1:5]
ls = json.load(open(ls_dir + "/summary.json"))
rt = json.load(open(rt_dir + "/summary.json"))
# The sites' clocks: plant_sim, or the nodes with a local drive (the worse site).
clocks = [json.load(open(f)) for f in sorted(glob.glob(rt_dir + "/logs/*.json"))]
clocks = [c for c in clocks if isinstance(c, dict) and "plant_overruns" in c]
assert clocks, "no site clock's report"
plant = {"plant_overruns": max(c["plant_overruns"] for c in clocks),
         "skipped_ticks": max(c["skipped_ticks"] for c in clocks)}
text = open(scenario).read()
settle_s = float(re.search(r"^settle_s:\s*([0-9.eE+-]+)", text, re.M).group(1))
rate = re.search(r"^\s+reengage_rate_m_per_s:\s*([0-9.eE+-]+)", text, re.M)
reengage_rate = float(rate.group(1)) if rate else 0.05  # the default of scenario/scenario.hpp
period_s = rt["period_s"]
# RFOB too: in a SAFE episode the slave's observer sees zero current, and
# its estimate settles with the control. After a fail-safe episode the
# position functions return to their reference at reengage_rate: that
# return is left out as well.
ls_err, _ = in_charge_errors(ls_dir + "/trace.csv", period_s, settle_s, rfob_in_charge=True,
                             reengage_rate_m_per_s=reengage_rate)
err, left_out = in_charge_errors(rt_dir + "/trace.csv", period_s, settle_s, rfob_in_charge=True,
                                 reengage_rate_m_per_s=reengage_rate)
print("attempt", attempt)
good = True
def check(ok, what):
    global good
    good &= bool(ok)
    print(("  ok   " if ok else "  FAIL ") + what)
check(rt["finite"], "finite")
check(left_out <= 0.5,
      "control in charge for %.1f %% of the settled rows (at least half; left out %.2f s: a node in HOLD/SAFE "
      "or less than %.2f s + the return at %g m/s after; coordinator hold episodes %d)"
      % (100 * (1 - left_out), left_out * (rt["duration_s"] - settle_s), RECOVERY_S, reengage_rate,
         rt.get("hold_episodes", -1)))
# The bars' scales (the master's motion, the peak contact force) from the
# lockstep run: in a stall's SAFE episode the arms move otherwise.
bars = {"position_error_rms_m": (0.005, "master_motion_p2p_m", "um", 1e6),
        "force_error_rms_N": (0.05, "peak_contact_force_N", "N", 1.0),
        "rfob_error_rms_N": (0.05, "peak_contact_force_N", "N", 1.0)}
for k, (share, ref, unit, f) in bars.items():
    check(err[k] <= share * ls[ref], "%s %.4g %s <= %g %% of %s %.4g (whole run %.4g)"
          % (k, f * err[k], unit, 100 * share, ref, ls[ref], f * rt[k]))
    # Against lockstep: printed, not judged. The host's scheduling in the
    # same run sets how stale the states the coordinator combines are (the
    # per-node server serves each node with the others' newest), so this
    # ratio moves with it: 1.2 to 5.7 x for the position error over one
    # afternoon, the same with the binaries before and after a change, while
    # the bars above held with a 4 x margin at the worst.
    print("  info %s %.4g %s = %.1f x lockstep %.4g %s" % (k, f * err[k], unit, err[k] / ls_err[k], f * ls_err[k], unit))
# The machine's floor: ticks the site clock's own timer released more than
# half a period late (those past the deadline skipped), measured in this
# run, on each vCPU the tick's path uses (tests/integration/deadline_bar.py;
# three or four processes).
bar, floor, n = deadline_bar(0.01, plant["plant_overruns"], rt["ticks"], 3 + (len(clocks) == 1))
check(rt["deadline_miss_on_time_fraction"] <= bar,
      "deadline misses on ticks released on time %.3f %% <= %s "
      "(in all %.3f %%; plant overruns %d, skipped ticks %d)"
      % (100 * rt["deadline_miss_on_time_fraction"], describe(0.01, floor, n), 100 * rt["deadline_miss_fraction"],
         plant["plant_overruns"], plant["skipped_ticks"]))
print("  latency p50 %.1f us, p99 %.1f us, max %.1f us; no fresh command %d ticks"
      % (rt["latency_p50_us"], rt["latency_p99_us"], rt["latency_max_us"], rt["no_fresh_command_ticks"]))
sys.exit(0 if good else 1)
PY
      then exit 0; fi
    done
    fail "realtime run missed the bars twice"
    ;;
  child_failure)
    # A process that dies ends the run with a non-zero exit naming it.
    "$launch" "$scen/default.yaml" --out "$work/run" --duration 60 --domain "$domain" --no-plot -q 2> "$work/launch.err" &
    pl=$!
    for _ in $(seq 100); do
      pid=$(pgrep -f "slave_node.*--domain $domain " || true)
      [ -n "$pid" ] && grep -q "ready" "$work/run/logs/slave_node.log" 2>/dev/null && break
      sleep 0.1
    done
    [ -n "$pid" ] || fail "slave_node did not start"
    sleep 0.5
    kill -KILL $pid
    set +e
    wait $pl
    rc=$?
    set -e
    [ $rc -ne 0 ] || fail "launcher exited 0 after a child was killed"
    grep -q "slave_node was killed by signal 9" "$work/launch.err" || { cat "$work/launch.err"; fail "the dead child was not named"; }
    rows=$(($(wc -l < "$work/run/trace.csv") - 1))
    [ "$rows" -gt 0 ] || fail "no rows recorded before the failure"
    python3 -c "import csv,sys; r=list(csv.reader(open(sys.argv[1]))); n=len(r[0]); assert all(len(x)==n for x in r), 'ragged csv'" "$work/run/trace.csv"
    echo "launcher exit $rc, $rows complete rows kept: $(grep -m1 'killed' "$work/launch.err")"
    ;;
  fault_*)
    # Fail-safe behaviour in realtime mode (checked from the trace by
    # check_fault.py). pick_pid waits until the process runs in this domain.
    pick_pid() {
      local pat=$1 pid=""
      for _ in $(seq 100); do
        pid=$(pgrep -f "$pat.*--domain $domain " | head -n1 || true)
        [ -n "$pid" ] && break
        sleep 0.1
      done
      echo "$pid"
    }
    wait_run_time() {  # wait until the run has recorded about $1 seconds
      # The row count is worked out once: a python3 start per poll takes
      # over a second while the realtime processes hold both vCPUs, and the
      # fault then lands seconds later than meant.
      local rows
      rows=$(python3 -c "print(int($1/0.001))")
      for _ in $(seq 600); do
        if [ -f "$work/run/trace.csv" ] && [ "$(wc -l < "$work/run/trace.csv")" -gt "$rows" ]; then return 0; fi
        sleep 0.05
      done
      return 1
    }
    check="$src/tests/integration/check_fault.py"
    case "$case_name" in
      fault_coordinator_kill|fault_coordinator_restart)
        extra=(--keep-going)
        [ "$case_name" = fault_coordinator_restart ] && extra=(--restart --restart-delay-ms 500)
        "$launch" "$scen/default.yaml" --out "$work/run" --duration 12 --domain "$domain" --mode realtime --no-plot -q "${extra[@]}" &
        pl=$!
        wait_run_time 7.0 || fail "the run did not start"
        kill -KILL "$(pick_pid function_coordinator)"
        set +e; wait $pl; rc=$?; set -e
        [ $rc -eq 3 ] || fail "launcher exit $rc, expected 3 (completed with faults)"
        python3 "$check" "${case_name#fault_}" "$work/run"
        ;;
      fault_slave_kill)
        "$launch" "$scen/default.yaml" --out "$work/run" --duration 8 --domain "$domain" --mode realtime --no-plot -q --keep-going &
        pl=$!
        wait_run_time 4.0 || fail "the run did not start"
        kill -KILL "$(pick_pid slave_node)"
        set +e; wait $pl; rc=$?; set -e
        [ $rc -eq 3 ] || fail "launcher exit $rc, expected 3"
        python3 "$check" slave_kill "$work/run"
        ;;
      fault_stall)
        "$launch" "$scen/default.yaml" --out "$work/run" --duration 8 --domain "$domain" --mode realtime --no-plot -q --keep-going &
        pl=$!
        wait_run_time 3.0 || fail "the run did not start"
        pid=$(pick_pid slave_node)
        kill -STOP "$pid"; sleep 0.2; kill -CONT "$pid"
        set +e; wait $pl; rc=$?; set -e
        [ $rc -eq 0 ] || fail "launcher exit $rc, expected 0 (nothing died)"
        python3 "$check" stall "$work/run"
        ;;
      fault_standby)
        # A hot-standby coordinator takes over: control continues, no HOLD.
        "$launch" "$scen/default.yaml" --out "$work/run" --duration 10 --domain "$domain" --mode realtime --no-plot -q --keep-going --standby-coordinator &
        pl=$!
        wait_run_time 5.0 || fail "the run did not start"
        at=$(($(wc -l < "$work/run/trace.csv") - 1))
        kill -KILL "$(pgrep -f "function_coordinator.*--domain $domain .*--expect-recorder" | head -n1)"
        set +e; wait $pl; rc=$?; set -e
        [ $rc -eq 3 ] || fail "launcher exit $rc, expected 3 (completed with faults)"
        python3 "$check" standby "$work/run" "$at"
        ;;
      fault_impersonator)
        # A foreign participant follows the run and publishes commands for
        # the current tick under the coordinator's id.
        # (1) At the default ownership strength (plausible and absurd values):
        #     exclusive ownership keeps them from the nodes while the real
        #     coordinator is alive; the run meets its bars within 2x of a
        #     clean run.
        # (2) Stronger than the coordinator, absurd values only: they reach
        #     the nodes and are rejected and counted; nothing absurd is
        #     applied (the nodes HOLD, currents stay within limits).
        # A plausible impersonator stronger than the coordinator can only be
        # kept out by DDS Security (integration.security).
        "$launch" "$scen/default.yaml" --out "$work/base" --duration 8 --domain "$domain" --mode realtime --no-plot -q
        cfg="$work/cyclonedds.xml"
        sed "s/id=\"any\"/id=\"$domain\"/" "$src/deploy/cyclonedds/loopback.xml" > "$cfg"
        inject=("$build/tests/integration/inject_bad_samples" "$scen/default.yaml" --mode realtime --rt-priority 0
                --domain "$domain" --dds-config "$cfg" --impersonate)
        for phase in weak strong; do
          dur=8; [ $phase = strong ] && dur=5
          "$launch" "$scen/default.yaml" --out "$work/$phase" --duration $dur --domain "$domain" --mode realtime --no-plot -q &
          pl=$!
          for _ in $(seq 300); do [ -f "$work/$phase/trace.csv" ] && [ "$(wc -l < "$work/$phase/trace.csv")" -gt 1000 ] && break; sleep 0.05; done
          if [ $phase = weak ]; then
            "${inject[@]}" --duration 8 --for 5 > "$work/inject_$phase.log" 2>&1
          else
            "${inject[@]}" --duration 5 --for 2 --strength 1000 --absurd-only > "$work/inject_$phase.log" 2>&1
          fi
          set +e; wait $pl; rc=$?; set -e
          [ $rc -eq 0 ] || fail "$phase: launcher exit $rc"
        done
        python3 - "$work/base/summary.json" "$work/weak" "$work/strong" <<'PY'
import csv, glob, json, sys
base = json.load(open(sys.argv[1]))
weak = json.load(open(sys.argv[2] + "/summary.json"))
ok = True
def check(c, what):
    global ok
    print(("  ok   " if c else "  FAIL ") + what); ok = ok and c
for k in ("position_error_rms_m", "force_error_rms_N", "rfob_error_rms_N"):
    check(weak[k] <= 2.0 * base[k], f"weak impersonator: {k} {weak[k]:.3g} <= 2 x clean run {base[k]:.3g}")
implausible = sum(json.load(open(p))["rejected"].get("implausible", 0)
                  for p in glob.glob(sys.argv[3] + "/logs/*_node*.json"))
check(implausible > 0, f"strong impersonator: {implausible} absurd commands rejected and counted")
rows = list(csv.DictReader(open(sys.argv[3] + "/trace.csv")))
a_max = max(max(abs(float(r["a_m"])), abs(float(r["a_s"]))) for r in rows)
i_max = max(max(abs(float(r["i_m"])), abs(float(r["i_s"]))) for r in rows)
check(a_max < 1e4, f"no absurd acceleration applied (max |a| {a_max:.3g} m/s^2)")
check(i_max <= 50.0, f"currents within the limit (max {i_max:.3g} A)")
sys.exit(0 if ok else 1)
PY
        ;;
      fault_packet_loss)
        "$launch" "$scen/default.yaml" --out "$work/base" --duration 10 --domain "$domain" --mode realtime --no-plot -q
        "$launch" "$scen/default.yaml" --out "$work/run" --duration 10 --domain "$domain" --mode realtime --no-plot -q --xmit-lossiness 50
        python3 "$check" packet_loss "$work/run" "$work/base"
        ;;
    esac
    ;;
  *)
    fail "unknown case $case_name"
    ;;
esac
