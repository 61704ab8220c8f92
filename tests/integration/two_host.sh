#!/usr/bin/env bash
# two_host.sh BUILD_DIR SOURCE_DIR DOMAIN [SECONDS]
#
# The two-site deployment of docs/deploy.md, with two network namespaces as
# the two hosts: "master" and "slave", joined by a veth pair with
# 203.0.113.1/24 and 203.0.113.2/24 (TEST-NET-3, only inside the namespaces;
# nothing touches the host's own interfaces). Each site runs its processes
# with deploy/cyclonedds/two-host.xml pinned to its veth end by name and the
# two addresses as peers — multicast off, so discovery is the unicast the
# real deployment uses:
#   master: plant_sim --manipulators master, master_node, function_coordinator,
#           and teleop_record (the trace, for the control-quality figures)
#   slave:  plant_sim --manipulators slave, slave_node
#
#  1. lockstep, 3 s: every process completes every tick, no sample rejected,
#     and the recorded trace equals the in-process run byte for byte;
#  2. realtime at 1 kHz with the two plants' tick clocks set apart by the
#     plant_sim test hooks: phases of 0, 0.25, 0.5 and 0.9 of a period, then
#     the slave's clock 200 ppm slow and 200 ppm fast (at 200 ppm the phase
#     sweeps a whole period in 5 s), SECONDS each (default 10). Every case
#     must pass; the round is retried once when a case misses (the host
#     stalls a shared VM now and then);
#  3. the baseline, before the first case and after every case: the
#     launcher's single-plant topology (teleop_launch, one plant_sim for both
#     manipulators, so no phase between site clocks) in the master
#     namespace, SECONDS each. The VM's own latency moves by half from one
#     minute to the next, so each case is judged against the two baselines
#     beside it, taken just before and just after it.
#
# Bars for every case of 2, against the mean of its two baselines:
#   - each site's latency p50 ≤ 1.3 × the baseline's;
#   - each site's deadline misses ≤ 2 × the baseline's + 0.2 % (absolute)
#     + the machine's floor in the case, counted on the ticks the site's
#     plant_sim released on time (within half a period;
#     deadline_miss_on_time_fraction): a tick the plant's own timer woke
#     late for is the machine's floor, measured by the plant in the same run
#     as cyclictest would; the host's stalls come minutes apart, not in step
#     with the cases, so the case adds both sites' floors measured in it
#     (each plant sees its own vCPU; a site's ticks cross both: the union
#     bound, tests/integration/deadline_bar.py). All misses are printed;
#   - each node's rejected samples ≤ 0.1 % of the ticks;
#   - position, force and RFOB error rms ≤ 2 × the lockstep (in-process)
#     errors of the same duration. The trace joins the two sites' states by
#     tick, and the sites' ticks are released up to a period apart (their
#     phase) and drift (the skew): the errors are taken at equal instants,
#     the slave site's columns interpolated to the master site's release
#     times (both namespaces share CLOCK_MONOTONIC; each plant_sim reports
#     its tick-0 release and skew). The by-tick figures are printed beside.
#     They are taken while the control is in charge: rows where a node is
#     in HOLD or SAFE (a host stall longer than hold_after_s makes the
#     fail-safe engage on this VM, in any topology) and the 0.25 s after
#     are left out, and printed with the baselines' share. With each site on
#     a vCPU of its own, a stall of one vCPU freezes one site only, and the
#     coordinator then HOLDs as it must (the baseline's single plant freezes
#     with everything else and comes back in step); so the share is not
#     judged against the baseline, only required to leave half the run.
#  4. the link between the namespaces (default_delayed.yaml, teleop_link in
#     the master namespace joining the master site's domain to the slave
#     site's, DOMAIN + 1): lockstep byte for byte as teleop_sim, and one
#     realtime run against the link's bars and delays (see that part).
# In the lockstep run and every case of 2, each process's estimate of each
# peer's clock offset from the heartbeats' round trips (the reports'
# clock_offsets) must satisfy |offset| <= uncertainty + 20 us, the true
# offset being 0 (both namespaces share CLOCK_MONOTONIC), and cover every
# other process; the largest uncertainty is printed (clock_check.py).
# Each figure is printed with the baseline's beside it.
# Cleans up its namespaces whatever happens. Exit 77 (ctest: skipped) where
# namespaces cannot be made (no root / CAP_NET_ADMIN, no iproute2).
set -euo pipefail
build=$1 src=$2 domain=$3 seconds=${4:-10}

# shellcheck source=lib.sh
. "$(dirname "${BASH_SOURCE[0]}")/lib.sh"
need ip "ip (iproute2) not found: apt-get install iproute2"
need python3 "python3 not found"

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
# Each site on a CPU of its own, as on two machines (with one CPU, both).
cpu_m=0 cpu_s=1
[ "$(nproc)" -ge 2 ] || cpu_s=0
period_s=$(python3 -c "import sys,re; print(re.search(r'^period_s:\s*([0-9.eE+-]+)', open(sys.argv[1]).read(), re.M).group(1))" "$scenario")

# run LABEL MODE SECONDS [PLANT_MASTER_ARGS -- PLANT_SLAVE_ARGS]: the two
# sites in their own namespaces and teleop_record on the master site. With
# run_scenario set to a scenario with a link, the slave site is on domain
# + 1 and teleop_link, in the master namespace, joins the two domains (its
# participant on the slave's domain reaches the slave site over the veth
# pair, as a gateway at the master site would).
run() {
  local label=$1 mode=$2 seconds=$3 dir="$work/$1"
  shift 3
  local pm_args=() ps_args=() side=m
  for a in "$@"; do
    if [ "$a" = -- ]; then side=s; continue; fi
    if [ $side = m ]; then pm_args+=("$a"); else ps_args+=("$a"); fi
  done
  mkdir -p "$dir"
  local m_env=(TELEOP_DDS_INTERFACE="$veth_m" TELEOP_PEER_MASTER="$addr_m" TELEOP_PEER_SLAVE="$addr_s")
  local s_env=(TELEOP_DDS_INTERFACE="$veth_s" TELEOP_PEER_MASTER="$addr_m" TELEOP_PEER_SLAVE="$addr_s")
  local scen_run=${run_scenario:-$scenario} dom_s=$domain
  [ -n "${run_scenario:-}" ] && dom_s=$((domain + 1))
  local common=("$scen_run" --mode "$mode" --duration "$seconds" --dds-config "$profile" --startup-timeout 60)
  local names=() run_pids=()
  start() {  # NAME master|slave PROGRAM_PATH [ARGS...]
    local name=$1 site=$2 program=$3 ns=$ns_m cpu=$cpu_m dom=$domain
    local -a site_env=("${m_env[@]}")
    if [ "$site" = slave ]; then ns=$ns_s site_env=("${s_env[@]}") cpu=$cpu_s dom=$dom_s; fi
    shift 3
    ip netns exec "$ns" env "${site_env[@]}" taskset -c "$cpu" timeout $((${seconds%.*} + 90)) "$program" \
      "${common[@]}" --domain "$dom" --report "$dir/$name.json" "$@" > "$dir/$name.log" 2>&1 &
    run_pids+=($!)
    pids+=($!)
    names+=("$name")
  }
  if [ -n "${run_scenario:-}" ]; then
    start teleop_link master "$build/tools/teleop_link/teleop_link" --remote-domain "$dom_s" \
      --remote-dds-config "$profile"
  fi
  start recorder master "$build/tools/teleop_record/teleop_record" --out "$dir/rec" --no-plot -q
  for _ in $(seq 300); do
    grep -q '^teleop_record: recording ' "$dir/recorder.log" && break
    sleep 0.05
  done
  start plant_master master "$build/plant_sim/plant_sim" --manipulators master --expect-recorder "${pm_args[@]}"
  start master_node master "$build/master_node/master_node"
  start function_coordinator master "$build/function_coordinator/function_coordinator" --expect-recorder
  start plant_slave slave "$build/plant_sim/plant_sim" --manipulators slave --expect-recorder "${ps_args[@]}"
  start slave_node slave "$build/slave_node/slave_node"
  local i rc
  for i in "${!names[@]}"; do
    rc=0
    wait "${run_pids[$i]}" || rc=$?
    [ "$rc" -eq 0 ] || fail "$label: ${names[$i]} exited $rc"
  done
}

# baseline LABEL SECONDS: the launcher's single-plant topology in the
# master namespace (its own loopback configuration).
baseline() {
  local label=$1 seconds=$2
  ip netns exec "$ns_m" timeout $((${seconds%.*} + 90)) "$build/tools/teleop_launch/teleop_launch" \
    "$scenario" --out "$work/$label" --mode realtime --duration "$seconds" --domain "$domain" \
    --no-plot -q > "$work/$label.log" 2>&1 || fail "baseline $label: teleop_launch failed ($(tail -n 3 "$work/$label.log"))"
}

# The lockstep errors of a duration, from the in-process run (identical to
# lockstep over DDS, checked in step 1).
lockstep_errors() {  # SECONDS
  [ -f "$work/sim$1/summary.json" ] && return 0
  "$build/tools/teleop_sim/teleop_sim" "$scenario" --out "$work/sim$1" --duration "$1" --no-plot -q
}

echo "two hosts: $ns_m ($veth_m $addr_m) <-> $ns_s ($veth_s $addr_s), domain $domain"

run lockstep lockstep 3
lockstep_errors 3
cmp "$work/sim3/trace.csv" "$work/lockstep/rec/trace.csv" || fail "lockstep across the namespaces: the trace differs from the in-process run"
python3 - "$work/lockstep" <<'PY' || fail "lockstep across the namespaces"
import json, sys
d = sys.argv[1]
good = True
for name in ("plant_master", "plant_slave", "master_node", "slave_node", "function_coordinator"):
    r = json.load(open("%s/%s.json" % (d, name)))
    ok = r["exit_code"] == 0 and r["ticks"] == 3000 and r["rejected_samples"] == 0
    print("  %s %-20s ticks %d/3000, rejected %d" % ("ok  " if ok else "FAIL", name, r["ticks"], r["rejected_samples"]))
    good &= ok
sys.exit(0 if good else 1)
PY
echo "lockstep across the namespaces, 3 s: every tick, nothing rejected, trace identical to the in-process run"
# Every process's estimate of each peer's clock offset (the heartbeats' round
# trips): both namespaces share CLOCK_MONOTONIC, so every true offset is 0.
python3 "$src/tests/integration/clock_check.py" "$work/lockstep" recorder plant_master plant_slave \
  master_node slave_node function_coordinator || fail "lockstep across the namespaces: a clock offset estimate"

# One round of the realtime cases and their baselines, judged (rc 1 when a
# case misses a bar).
realtime_round() {
  local round=$1 n=0 phase skew offset
  cases=()
  baseline "r${round}_base_0" "$seconds"
  for phase in 0 0.25 0.5 0.9; do
    offset=$(python3 -c "print(float('$phase') * float('$period_s'))")
    run "r${round}_phase_$phase" realtime "$seconds" --start-offset-s 0 -- --start-offset-s "$offset"
    n=$((n + 1))
    baseline "r${round}_base_$n" "$seconds"
    cases+=("r${round}_phase_$phase:r${round}_base_$((n - 1)):r${round}_base_$n:phase $phase of a period:$phase:0")
  done
  for skew in 200 -200; do
    run "r${round}_skew_$skew" realtime "$seconds" --start-offset-s 0 -- --start-offset-s 0 --clock-skew-ppm "$skew"
    n=$((n + 1))
    baseline "r${round}_base_$n" "$seconds"
    cases+=("r${round}_skew_$skew:r${round}_base_$((n - 1)):r${round}_base_$n:slave clock $skew ppm:0:$skew")
  done
  lockstep_errors "$seconds"
  PYTHONDONTWRITEBYTECODE=1 PYTHONPATH="$src/tests/integration" python3 - "$work" "$period_s" "$seconds" "$scenario" "${cases[@]}" <<'PY'
import json, re, sys
work, period_s, seconds, scenario, cases = sys.argv[1], float(sys.argv[2]), sys.argv[3], sys.argv[4], sys.argv[5:]
settle_s = float(re.search(r"^settle_s:\s*([0-9.eE+-]+)", open(scenario).read(), re.M).group(1))
load = lambda p: json.load(open(p))
ticks = round(float(seconds) / period_s)
ls = load("%s/sim%s/summary.json" % (work, seconds))

# Rows where the control is in charge, and the errors over them (one plant's
# trace by tick; two sites' at equal instants): tests/integration/trace_check.py.
from trace_check import RECOVERY_S, in_charge_errors, left_out_fraction
from clock_check import check_offsets
rate = re.search(r"^\s+reengage_rate_m_per_s:\s*([0-9.eE+-]+)", open(scenario).read(), re.M)
reengage_rate = float(rate.group(1)) if rate else 0.05  # the default of scenario/scenario.hpp

def describe(label, b):
    return ("%s: latency p50 %.1f us, deadline misses %.3f %% on time (%.3f %% in all, plant overruns %d), "
            "rejected %d, position error rms %.2f um"
            % (label, b["latency_p50_us"], 100 * b["deadline_miss_on_time_fraction"],
               100 * b["deadline_miss_fraction"], b["plant_overruns"], b["rejected_samples"],
               1e6 * b["position_error_rms_m"]))
print("lockstep (in-process), %s s: position error rms %.2f um, force %.4f N, RFOB %.4f N"
      % (seconds, 1e6 * ls["position_error_rms_m"], ls["force_error_rms_N"], ls["rfob_error_rms_N"]))
failed = []
for case in cases:
    label, before, after, what, want_phase, want_skew = case.split(":")
    d = "%s/%s" % (work, label)
    bases = [load("%s/%s/summary.json" % (work, b)) for b in (before, after)]
    base = lambda key: sum(b[key] for b in bases) / len(bases)
    b_p50, b_miss = base("latency_p50_us"), base("deadline_miss_on_time_fraction")
    b_miss_all = base("deadline_miss_fraction")
    rec = load("%s/rec/summary.json" % d)
    good = True
    lines = []
    def check(ok, text):
        global good
        good &= bool(ok)
        lines.append("    %s %s" % ("ok  " if ok else "FAIL", text))
    plants = {site: load("%s/plant_%s.json" % (d, site)) for site in ("master", "slave")}
    phase_us = (plants["slave"]["clock_phase_us"] - plants["master"]["clock_phase_us"]) % (period_s * 1e6)
    start_ms = (plants["slave"]["clock_t0_ns"] - plants["master"]["clock_t0_ns"]) * 1e-6
    check(abs(phase_us - float(want_phase) * period_s * 1e6) < 0.5 and
          plants["slave"]["clock_skew_ppm"] == float(want_skew) and plants["master"]["clock_skew_ppm"] == 0,
          "the clocks ran as asked: phase %.1f us, slave skew %g ppm"
          % (phase_us, plants["slave"]["clock_skew_ppm"]))
    # The machine's floor in this case: the share of ticks each site's plant
    # timer woke more than half a period late for. Each site's plant sees
    # its own vCPU only, and a site's ticks cross both (its node to the
    # coordinator on the master's): the union bound is their sum
    # (tests/integration/deadline_bar.py). A host stall during the case is
    # the machine's, not the topology's, and the baselines beside it need
    # not have met one.
    floor = sum(r["plant_overruns"] for r in plants.values()) / max(1, ticks)
    for site, r in plants.items():
        check(r["exit_code"] == 0 and r["ticks"] == ticks, "%s plant: %d/%d ticks" % (site, r["ticks"], ticks))
        check(r["latency_p50_us"] <= 1.3 * b_p50,
              "%s site latency p50 %.1f us <= 1.3 x baseline %.1f us (p99 %.1f, max %.1f)"
              % (site, r["latency_p50_us"], b_p50, r["latency_p99_us"], r["latency_max_us"]))
        check(r["deadline_miss_on_time_fraction"] <= 2 * b_miss + 0.002 + floor,
              "%s site deadline misses %.3f %% on time <= 2 x baseline %.3f %% + 0.2 %% + both sites' "
              "floor %.3f %% (in all %.3f %%, baseline %.3f %%; plant overruns %d, skipped %d)"
              % (site, 100 * r["deadline_miss_on_time_fraction"], 100 * b_miss, 100 * floor,
                 100 * r["deadline_miss_fraction"], 100 * b_miss_all, r["plant_overruns"], r["skipped_ticks"]))
    for node in ("master_node", "slave_node"):
        r = load("%s/%s.json" % (d, node))
        # A tick its plant skipped (its machine stalled past the deadline)
        # was never sensed.
        sensed = ticks - plants[node.split("_")[0]]["skipped_ticks"]
        check(r["exit_code"] == 0 and r["ticks"] >= 0.99 * sensed,
              "%s: %d/%d ticks acted on (>= 99 %% of the %d its plant published)" % (node, r["ticks"], ticks, sensed))
        check(r["rejected_samples"] <= 0.001 * ticks,
              "%s rejected %d <= 0.1 %% of %d ticks (baseline, all processes: %d, %d); no fresh command %d"
              % (node, r["rejected_samples"], ticks, bases[0]["rejected_samples"], bases[1]["rejected_samples"],
                 r["no_fresh_command_ticks"]))
    c = load("%s/function_coordinator.json" % d)
    ages = ", ".join("%s p50 %.0f / p99 %.0f / max %.0f us" % (k, v["p50_us"], v["p99_us"], v["max_us"])
                     for k, v in c["other_state_age_us"].items())
    lines.append("    .... other site's state age when a node is served: %s; hold episodes %d"
                 % (ages, c["hold_episodes"]))
    check(rec["complete"], "recorded %d/%d rows" % (rec["ticks"], ticks))
    # Both namespaces share CLOCK_MONOTONIC: every true clock offset is 0.
    offsets_ok, offset_lines, _ = check_offsets(d, ("recorder", "plant_master", "plant_slave", "master_node",
                                                    "slave_node", "function_coordinator"))
    good &= offsets_ok
    lines.extend(offset_lines)
    eq, left_out = in_charge_errors("%s/rec/trace.csv" % d, period_s, settle_s, plants["master"], plants["slave"],
                                   rfob_in_charge=True, reengage_rate_m_per_s=reengage_rate)
    b_left_out = sum(left_out_fraction("%s/%s/trace.csv" % (work, b), period_s, settle_s, reengage_rate) for b in (before, after)) / 2
    check(left_out <= 0.5,
          "control in charge for %.1f %% of the settled rows (at least half; left out: a node in HOLD/SAFE "
          "or less than %.2f s + the return at %g m/s after; baseline %.1f %% left out; hold episodes %d)"
          % (100 * (1 - left_out), RECOVERY_S, reengage_rate, 100 * b_left_out, c["hold_episodes"]))
    for key, unit, scale in (("position_error_rms_m", "um", 1e6), ("force_error_rms_N", "N", 1),
                             ("rfob_error_rms_N", "N", 1)):
        check(eq[key] <= 2 * ls[key],
              "%s %.4g %s <= 2 x lockstep %.4g (baseline %.4g; by tick %.4g)"
              % (key, scale * eq[key], unit, scale * ls[key], scale * base(key), scale * (rec[key] or 0)))
    print("%s %s, %s s (measured phase %.1f us; slave tick 0 %.3f ms after the master's):"
          % ("ok  " if good else "FAIL", what, seconds, phase_us, start_ms))
    print("    baseline %s" % describe("before", bases[0]))
    print("    baseline %s" % describe("after", bases[1]))
    print("\n".join(lines))
    if not good:
        failed.append(what)
if failed:
    print("FAIL: " + "; ".join(failed))
    sys.exit(1)
print("every case passed")
PY
}

# A shared VM's host stops it for tens of milliseconds now and then (seen:
# a 26 ms stall, five HOLD episodes in one case): one retry of the round, as
# realtime_default and security.sh retry theirs.
if ! realtime_round 1; then
  echo "retrying the realtime cases once (the host stalls a shared VM now and then)"
  realtime_round 2 || fail "a realtime case missed its bars twice"
fi

# The link between the namespaces (scenarios/default_delayed.yaml: 25 ms one
# way, 10 % jitter, 1 % loss, TDPA), teleop_link in the master namespace:
#  - lockstep, 3 s: the trace equals teleop_sim's byte for byte, and the
#    clock offsets hold as above;
#  - realtime, SECONDS: complete; the position error <= 10 % of the master's
#    motion and no port's energy below -1 mJ (the link's bars) while the
#    control is in charge; the two directions' delivered delays (each end's
#    tick less the sample's, from the trace) at the in-process run's median
#    plus half a tick (realtime rounds the delay up to ticks, the in-process
#    run to the nearest) within a tick, and their half difference, the offset between the two
#    sites' ticks, within 3 jitter_s + a tick (the sites start aligned by
#    the clock offset estimate through the jittered link). One retry.
run_scenario="$src/scenarios/default_delayed.yaml"
run bridged_lockstep lockstep 3
"$build/tools/teleop_sim/teleop_sim" "$run_scenario" --out "$work/sim_delayed3" --duration 3 --no-plot -q
cmp "$work/sim_delayed3/trace.csv" "$work/bridged_lockstep/rec/trace.csv" \
  || fail "lockstep through teleop_link across the namespaces: the trace differs from the in-process run"
python3 "$src/tests/integration/clock_check.py" "$work/bridged_lockstep" recorder plant_master plant_slave \
  master_node slave_node function_coordinator || fail "lockstep through teleop_link: a clock offset estimate"
echo "lockstep through teleop_link across the namespaces, 3 s: trace identical to the in-process run"
"$build/tools/teleop_sim/teleop_sim" "$run_scenario" --out "$work/sim_delayed" --duration "$seconds" --no-plot -q
bridged_ok=0
for attempt in 1 2; do
  run "bridged_rt$attempt" realtime "$seconds"
  if PYTHONDONTWRITEBYTECODE=1 PYTHONPATH="$src/tests/integration" python3 - "$work/sim_delayed" \
      "$work/bridged_rt$attempt" "$period_s" <<'PY'
import json, sys
from trace_check import in_charge_errors
from clock_check import check_offsets
from link_check import delay_checks
sim_dir, d, period = sys.argv[1], sys.argv[2], float(sys.argv[3])
sim = json.load(open(sim_dir + "/summary.json"))
rec = json.load(open(d + "/rec/summary.json"))
bridge = json.load(open(d + "/teleop_link.json"))
plants = {site: json.load(open("%s/plant_%s.json" % (d, site))) for site in ("master", "slave")}
good = True
def check(ok, text):
    global good
    good &= bool(ok)
    print("  %s %s" % ("ok  " if ok else "FAIL", text))
check(rec["complete"], "recorded %d rows" % rec["ticks"])
err, left_out = in_charge_errors(d + "/rec/trace.csv", period, 2.0, plants["master"], plants["slave"],
                                 rfob_in_charge=True)
check(left_out <= 0.5, "control in charge for %.1f %% of the settled rows" % (100 * (1 - left_out)))
check(err["position_error_rms_m"] <= 0.1 * sim["master_motion_p2p_m"],
      "position error %.1f um <= 10 %% of the master's motion %.1f mm (in process %.1f um)"
      % (1e6 * err["position_error_rms_m"], 1e3 * sim["master_motion_p2p_m"], 1e6 * sim["position_error_rms_m"]))
low = min(m["min_energy_J"] for m in rec["link"]["manipulators"].values())
check(low >= -1e-3, "lowest observed port energy %.3g J >= -1 mJ" % low)
for ok, text in delay_checks(rec, sim, bridge["link"]["states"]["jitter_s"], period):
    check(ok, text)
totals = bridge["totals"]
print("  .... teleop_link: states forwarded %d, lost %d, late %d; commands forwarded %d, lost %d, late %d"
      % (totals["state"]["forwarded"], totals["state"]["lost"], totals["state"]["late"],
         totals["command"]["forwarded"], totals["command"]["lost"], totals["command"]["late"]))
ok, lines, _ = check_offsets(d, ("recorder", "plant_master", "plant_slave", "master_node", "slave_node",
                                 "function_coordinator"))
good &= ok
print("\n".join(lines))
sys.exit(0 if good else 1)
PY
  then bridged_ok=1; break; fi
done
[ "$bridged_ok" = 1 ] || fail "realtime through teleop_link across the namespaces missed its bars twice"
echo "realtime through teleop_link across the namespaces: passed"
