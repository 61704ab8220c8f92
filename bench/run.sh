#!/usr/bin/env bash
# bench/run.sh BUILD_DIR [--quick] [--out FILE] [--keep] [--domain-base N]
#
# The benchmark suite of docs/performance.md (normally started by
# `./teleop bench [--quick]`):
#   1. in-process: teleop_bench (Google Benchmark: node, coordinator and plant
#      steps, coordinator scaling, the loop without trace) and teleop_sim on
#      default.yaml (the whole run with trace.csv);
#   2. ddsperf ping/pong on loopback, lockstep teleop_launch runs of
#      default.yaml, over plant_sim (4 hops a tick) and with `--drive local`
#      (each node simulates its manipulator, 2 hops a tick) in turn, ddsperf
#      again; then (full run) lockstep with every
#      process on CPU 0, ddsperf in waitset mode and pinned to one and to two
#      vCPUs, and a lockstep run under `perf stat --per-thread`;
#   3. realtime runs at 1, 2, 5 and 10 kHz, each over plant_sim and then with
#      `--drive local` (quick run: local at 1 kHz only), full run: at 1 kHz
#      also with idle CPUs polling, on one CPU, and through teleop_link
#      (default_delayed.yaml on two domains); each with cyclictest
#      alongside for the machine's floor (below);
#   4. lockstep runs of generated n = 2, 3, 4, 8 scenarios;
#   5. a realtime run at 1 kHz for the peak RSS of every process.
# Writes bench/results/latest.json (a full run, about 7 min) or
# BUILD_DIR/bench/quick.json (--quick, about 50 s: seconds-long runs for CI,
# no targets judged), then prints the table. Targets are reported, never
# enforced: the exit status is 1 only when a measurement could not be taken
# or a benchmarked step allocated (the step outputs are kept and named), 2 on
# bad arguments. DDS domains N..N+12 are used (--domain-base, default 200).
#
# The floor: during each realtime run cyclictest (Debian rt-tests) wakes one
# SCHED_FIFO thread at the processes' priority every period, for as many
# periods as the run has ticks. The share of its wake-ups so late that the
# system's median tick would not fit in the rest of the period is what this
# machine allows at best; the run's misses are judged against it. Without
# cyclictest the floor is skipped (said so, not a failure).
#
# Environment: TELEOP_BENCH_EXE overrides BUILD_DIR/bench/teleop_bench.
set -uo pipefail

HERE="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
ROOT="$(dirname "$HERE")"
TOOL="$HERE/benchtool.py"

usage() {
  sed -n '2,2p' "${BASH_SOURCE[0]}" | sed 's/^# /usage: /' >&2
  exit 2
}

[ $# -ge 1 ] || usage
case "$1" in -h|--help) set -- . --help ;; esac
BUILD="$(cd "$1" 2>/dev/null && pwd)" || { echo "bench: no build directory '$1'" >&2; exit 2; }
shift
QUICK=0
OUT=""
KEEP=0
DOMAIN_BASE=200
while [ $# -gt 0 ]; do
  case "$1" in
    --quick) QUICK=1 ;;
    --out) [ $# -ge 2 ] || usage; OUT="$2"; shift ;;
    --keep) KEEP=1 ;;
    --domain-base) [ $# -ge 2 ] || usage; DOMAIN_BASE="$2"; shift ;;
    -h|--help) awk 'NR > 1 && /^#/ { sub(/^# ?/, ""); print; next } NR > 1 { exit }' "${BASH_SOURCE[0]}"; exit 0 ;;
    *) echo "bench: unknown argument '$1'" >&2; usage ;;
  esac
  shift
done
case "$DOMAIN_BASE" in ''|*[!0-9]*) echo "bench: --domain-base needs a number" >&2; exit 2 ;; esac
if [ "$DOMAIN_BASE" -gt 217 ]; then echo "bench: --domain-base must be <= 217 (13 domains used, max 230)" >&2; exit 2; fi

BENCH_EXE="${TELEOP_BENCH_EXE:-$BUILD/bench/teleop_bench}"
SIM="$BUILD/tools/teleop_sim/teleop_sim"
LAUNCH="$BUILD/tools/teleop_launch/teleop_launch"
DEFAULT="$ROOT/scenarios/default.yaml"
DDS_URI="file://$ROOT/deploy/cyclonedds/loopback.xml"
for exe in "$BENCH_EXE" "$SIM" "$LAUNCH"; do
  [ -x "$exe" ] || { echo "bench: missing $exe (build first: ./teleop build)" >&2; exit 1; }
done
command -v ddsperf >/dev/null || { echo "bench: ddsperf not found (package cyclonedds-tools)" >&2; exit 1; }
command -v python3 >/dev/null || { echo "bench: python3 not found" >&2; exit 1; }
CYCLICTEST="$(command -v cyclictest || true)"
# Every realtime run is given this SCHED_FIFO priority (teleop_launch's
# default), so that cyclictest measures a thread of the same priority.
RT_PRIORITY=40
# cyclictest's histogram: 1 us bins up to 100 ms, past the host's longest
# stalls seen here (60 ms), so that the late fractions and the p99 are exact
# and a stall's length is known; later wake-ups only count as overflows.
FLOOR_HIST_US=100000

if [ "$QUICK" = 1 ]; then
  GB_ARGS=(--benchmark_min_time=0.05)
  SIM_RUNS=1; SIM_ARGS=(--duration 10)
  DDSPERF_S=3; EXTRA_DDSPERF_S=0; LOCKSTEP_RUNS=1; SCALE_RUNS=1; PROFILE=0
  LOCKSTEP_S=3; RT_S=3; SCALE_S=1; MEMORY_S=10
  # The local topology: one lockstep run, one short realtime run at 1 kHz.
  LOCAL_LOCKSTEP_RUNS=1; LOCAL_RT_RATES=(1000); LOCAL_RT_S=2
  [ -n "$OUT" ] || OUT="$BUILD/bench/quick.json"
else
  GB_ARGS=(--benchmark_min_time=0.3 --benchmark_repetitions=3 --benchmark_report_aggregates_only=true)
  SIM_RUNS=3; SIM_ARGS=()
  DDSPERF_S=10; EXTRA_DDSPERF_S=5; LOCKSTEP_RUNS=3; SCALE_RUNS=3; PROFILE=1
  LOCKSTEP_S=10; RT_S=20; SCALE_S=5; MEMORY_S=60
  LOCAL_LOCKSTEP_RUNS=3; LOCAL_RT_RATES=(1000 2000 5000 10000); LOCAL_RT_S=$RT_S
  [ -n "$OUT" ] || OUT="$HERE/results/latest.json"
fi

WORK="$(mktemp -d "${TMPDIR:-/tmp}/teleop-bench.XXXXXX")"
PONG_PID=""
HOLD_PID=""
FLOOR_PID=""
FAILED=0
cleanup() {
  if [ -n "$PONG_PID" ]; then kill "$PONG_PID" 2>/dev/null; wait "$PONG_PID" 2>/dev/null; fi
  if [ -n "$HOLD_PID" ]; then kill "$HOLD_PID" 2>/dev/null; wait "$HOLD_PID" 2>/dev/null; fi
  if [ -n "$FLOOR_PID" ]; then kill "$FLOOR_PID" 2>/dev/null; wait "$FLOOR_PID" 2>/dev/null; fi
  if [ "$KEEP" = 1 ] || [ "$FAILED" != 0 ]; then
    echo "bench: step outputs kept in $WORK" >&2
  else
    rm -rf "$WORK"
  fi
}
trap cleanup EXIT
trap 'echo "bench: interrupted" >&2; exit 130' INT TERM

START=$SECONDS
log() { printf 'bench: [%4ds] %s\n' "$((SECONDS - START))" "$*" >&2; }
# record STEP RC LOG: notes a failed step.
record() {
  if [ "$2" != 0 ]; then
    FAILED=1
    echo "$1: exit status $2, see $3" >>"$WORK/failures.txt"
    log "  FAILED ($1, exit $2): $(tail -n 3 "$3" 2>/dev/null | tr '\n' ' ' | cut -c1-300)"
  fi
}

# ddsperf_pair NAME DOMAIN SECONDS [waitset|-] [PONG_CPU PING_CPU]: ping/pong
# on loopback (listener-triggered unless waitset; pinned to CPUs if given),
# the ping's output in $WORK/NAME.txt.
ddsperf_pair() {
  local name="$1" domain="$2" secs="$3" trig="${4:--}" pin_pong=() pin_ping=()
  [ "$trig" = - ] && trig=""
  if [ $# -ge 6 ]; then pin_pong=(taskset -c "$5"); pin_ping=(taskset -c "$6"); fi
  CYCLONEDDS_URI="$DDS_URI" "${pin_pong[@]}" ddsperf -i "$domain" -D "$((secs + 10))" pong $trig \
    >"$WORK/$name.pong.txt" 2>&1 &
  PONG_PID=$!
  sleep 0.5
  CYCLONEDDS_URI="$DDS_URI" timeout "$((secs + 30))" "${pin_ping[@]}" ddsperf -i "$domain" -D "$secs" \
    ping $trig >"$WORK/$name.txt" 2>&1
  local rc=$?
  kill "$PONG_PID" 2>/dev/null; wait "$PONG_PID" 2>/dev/null; PONG_PID=""
  if [ "$rc" = 0 ] && [ "$(python3 "$TOOL" ddsperf "$WORK/$name.txt")" = null ]; then rc=3; fi
  record "$name" "$rc" "$WORK/$name.txt"
}

# launch NAME SCENARIO DOMAIN SECONDS [teleop_launch args]: one distributed
# run into $WORK/NAME.
launch() {
  local name="$1" scenario="$2" domain="$3" secs="$4"
  shift 4
  timeout --kill-after=10 "$(python3 -c "print(int($secs * 4 + 90))")" \
    "$LAUNCH" "$scenario" --out "$WORK/$name" --duration "$secs" --no-plot -q \
    --domain "$domain" "$@" >"$WORK/$name.log" 2>&1
  local rc=$?
  # A realtime run that could not keep up (exit 1 with a summary: ticks
  # lost, nodes gone SAFE) is still a measurement: noted, not a failure.
  if [ "$rc" = 1 ] && [[ " $* " == *" realtime "* ]] && [ -n "$(python3 "$TOOL" json-get "$WORK/$name/summary.json" deadline_miss_fraction)" ]; then
    echo "$name: teleop_launch exit 1 ($(tail -n 1 "$WORK/$name.log" | cut -c1-200))" >>"$WORK/notes.txt"
    log "  note: $(tail -n 1 "$WORK/$name.log" | cut -c1-200)"
    return
  fi
  record "$name" "$rc" "$WORK/$name.log"
}

# note TEXT: a remark for the results (notes), not a failure.
note() {
  echo "$1" >>"$WORK/notes.txt"
  log "  note: $1"
}

# start_floor NAME RATE SECONDS [CPUS]: cyclictest for the realtime run NAME,
# into $WORK/NAME.cyclictest.{json,log} (the JSON holds the histogram's
# non-empty bins, the full histogram goes nowhere). It waits for the first
# site clock's "starting N ticks" log line (plant_sim's, or with local drives
# a node's), so that it covers the ticks and not the start-up, then wakes
# RATE times a second for SECONDS, on an absolute timer like the sites'
# release clocks, pinned to the run's CPUs if given.
# --default-system: cyclictest would otherwise hold /dev/cpu_dma_latency at
# 0 (idle CPUs polling), changing the idle states of the run it sits beside.
start_floor() {
  local name="$1" rate="$2" secs="$3" cpus="${4:-}" pin=()
  FLOOR_PID=""
  [ -n "$CYCLICTEST" ] || return 0
  [ -n "$cpus" ] && pin=(-a "$cpus")
  local logs="$WORK/$name/logs"
  (
    # At rates the system cannot hold, its SCHED_FIFO threads leave normal
    # processes almost no CPU (at 5 kHz cyclictest once began 2.5 s late):
    # this watcher, and cyclictest's start-up after it, run at the
    # processes' priority.
    chrt -f -p "$RT_PRIORITY" "$BASHPID" >/dev/null 2>&1
    until grep -qs "starting [0-9]* ticks" "$logs"/*.log; do sleep 0.05; done
    exec "$CYCLICTEST" --default-system -m -q -t 1 --policy=fifo -p "$RT_PRIORITY" "${pin[@]}" \
      -i "$((1000000 / rate))" -l "$((rate * secs))" -h "$FLOOR_HIST_US" \
      --histfile=/dev/null --json="$WORK/$name.cyclictest.json"
  ) >"$WORK/$name.cyclictest.log" 2>&1 &
  FLOOR_PID=$!
}

# stop_floor NAME: after the run. cyclictest started with the first site's
# first tick and counts as many periods, so it ends about when the run's ticks do;
# one still running 2 s later (a run that stopped early, or one that never
# started) is stopped: on SIGTERM it still writes its results.
stop_floor() {
  local name="$1"
  [ -n "$FLOOR_PID" ] || return 0
  for _ in $(seq 20); do kill -0 "$FLOOR_PID" 2>/dev/null || break; sleep 0.1; done
  kill -TERM "$FLOOR_PID" 2>/dev/null
  wait "$FLOOR_PID" 2>/dev/null
  FLOOR_PID=""
  if [ ! -s "$WORK/$name.cyclictest.json" ]; then
    note "$name: no floor (cyclictest: $(tail -n 2 "$WORK/$name.cyclictest.log" 2>/dev/null | tr '\n' ' ' | cut -c1-200))"
  fi
}

# realtime NAME SCENARIO DOMAIN SECONDS RATE CPUS|- [teleop_launch args]: a
# realtime run at the bench's priority, with cyclictest alongside.
realtime() {
  local name="$1" scenario="$2" domain="$3" secs="$4" rate="$5" cpus="$6" pin=()
  shift 6
  [ "$cpus" = - ] && cpus=""
  [ -n "$cpus" ] && pin=(--cpus "$cpus")
  start_floor "$name" "$rate" "$secs" "$cpus"
  launch "$name" "$scenario" "$domain" "$secs" --mode realtime --rt-priority "$RT_PRIORITY" "${pin[@]}" "$@"
  stop_floor "$name"
}

# profile_lockstep DOMAIN: a lockstep run of default.yaml with `perf stat
# --per-thread` over a window of ticks (CPU time, context switches, syscalls,
# wake-ups per thread), into $WORK/profile. Skipped without perf.
profile_lockstep() {
  local dir="$WORK/profile" pids r0 r1 lpid
  if ! perf stat -e raw_syscalls:sys_enter,sched:sched_wakeup true >/dev/null 2>&1; then
    log "  perf (with tracepoints) not usable here: skipped"
    return
  fi
  mkdir -p "$dir"
  timeout --kill-after=10 120 "$LAUNCH" "$DEFAULT" --out "$dir/run" --duration 30 --no-plot -q \
    --domain "$1" --idle-latency-us 0 >"$dir/run.log" 2>&1 &
  lpid=$!
  for _ in $(seq 1 300); do
    [ -f "$dir/run/trace.csv" ] && [ "$(wc -l <"$dir/run/trace.csv")" -gt 2000 ] && break
    sleep 0.1
  done
  # timeout's child is the launcher; its children are the processes.
  local launcher
  launcher="$(pgrep -P "$lpid" -x teleop_launch | head -n 1)"
  pids="$(pgrep -P "$launcher" | paste -sd, -)"
  if [ -z "$launcher" ] || [ -z "$pids" ]; then
    wait "$lpid"; record profile 3 "$dir/run.log"; return
  fi
  pids="$pids,$launcher"
  : >"$dir/threads.txt"
  for p in ${pids//,/ }; do
    for t in /proc/"$p"/task/*; do
      echo "$p $(cat /proc/"$p"/comm 2>/dev/null) ${t##*/} $(cat "$t"/comm 2>/dev/null)" >>"$dir/threads.txt"
    done
  done
  r0="$(wc -l <"$dir/run/trace.csv")"
  perf stat --per-thread -x, -e task-clock,context-switches,cpu-migrations,raw_syscalls:sys_enter,sched:sched_wakeup \
    -p "$pids" -o "$dir/perfstat.csv" -- sleep 4 >/dev/null 2>&1
  r1="$(wc -l <"$dir/run/trace.csv")"
  echo "$((r1 - r0))" >"$dir/window_ticks.txt"
  wait "$lpid"
  record profile "$?" "$dir/run.log"
}

python3 "$TOOL" meta "$WORK/meta.json" "build_dir=\"$BUILD\"" \
  "commit=\"$(git -C "$ROOT" rev-parse HEAD 2>/dev/null || echo unknown)\"" \
  "ddsperf_s=$DDSPERF_S" "lockstep_s=$LOCKSTEP_S" "realtime_s=$RT_S" "scaling_s=$SCALE_S" \
  "memory_s=$MEMORY_S" "local_realtime_s=$LOCAL_RT_S" "domain_base=$DOMAIN_BASE" "rt_priority=$RT_PRIORITY" \
  "cyclictest=\"${CYCLICTEST:-not found}\"" "floor_hist_us=$FLOOR_HIST_US" || exit 1
mkdir -p "$WORK/scenarios"

# 1. in-process -------------------------------------------------------------
log "teleop_bench (Google Benchmark)"
"$BENCH_EXE" "${GB_ARGS[@]}" --benchmark_out="$WORK/gbench.json" --benchmark_out_format=json \
  >"$WORK/gbench.log" 2>&1
record teleop_bench "$?" "$WORK/gbench.log"
for i in $(seq 0 $((SIM_RUNS - 1))); do
  log "teleop_sim default.yaml (run $((i + 1)) of $SIM_RUNS)"
  # /usr/bin/time's "user sys" seconds give the CPU rate next to the wall-clock one.
  if [ -x /usr/bin/time ]; then
    /usr/bin/time -f '%U %S' -o "$WORK/sim$i.time" \
      "$SIM" "$DEFAULT" --out "$WORK/sim$i" --no-plot -q "${SIM_ARGS[@]}" >"$WORK/sim$i.log" 2>&1
  else
    "$SIM" "$DEFAULT" --out "$WORK/sim$i" --no-plot -q "${SIM_ARGS[@]}" >"$WORK/sim$i.log" 2>&1
  fi
  record "sim$i" "$?" "$WORK/sim$i.log"
done

# 2. lockstep against the DDS limit, measured side by side ------------------
# Like against like: the lockstep runs ask the kernel to keep idle CPUs
# polling (--idle-latency-us 0), and ddsperf gets the same condition from a
# holder process. Before it starts, ddsperf and one lockstep run show the
# default case, idle vCPUs halting.
if [ "$EXTRA_DDSPERF_S" -gt 0 ]; then
  log "ddsperf ping/pong with idle CPUs halting, ${EXTRA_DDSPERF_S} s"
  ddsperf_pair ddsperf_halting "$DOMAIN_BASE" "$EXTRA_DDSPERF_S"
  log "lockstep default.yaml with idle CPUs halting (the default), ${LOCKSTEP_S} s simulated"
  launch lockstep_halting "$DEFAULT" "$((DOMAIN_BASE + 3))" "$LOCKSTEP_S"
fi
# The quick run (part of every test run) leaves the idle states alone: on a
# VM with a CPU allowance, polling vCPUs use it up and the host then stalls
# the VM, which would hit the realtime tests that follow.
POLL=()
if [ "$QUICK" = 0 ]; then
  POLL=(--idle-latency-us 0)
  python3 "$TOOL" hold-idle-latency 0 "$WORK/idle_latency.txt" &
  HOLD_PID=$!
  for _ in $(seq 50); do [ -s "$WORK/idle_latency.txt" ] && break; sleep 0.1; done
else
  echo "not held: quick run" >"$WORK/idle_latency.txt"
fi
log "idle-state request for ddsperf: $(cat "$WORK/idle_latency.txt" 2>/dev/null || echo unknown)"
log "ddsperf ping/pong, ${DDSPERF_S} s (before)"
ddsperf_pair ddsperf_before "$DOMAIN_BASE" "$DDSPERF_S"
# The two topologies in turn, so that both see the same minutes of the VM.
for i in $(seq 0 $((LOCKSTEP_RUNS - 1))); do
  log "lockstep default.yaml, ${LOCKSTEP_S} s simulated (run $((i + 1)) of $LOCKSTEP_RUNS)"
  launch "lockstep$i" "$DEFAULT" "$((DOMAIN_BASE + 3))" "$LOCKSTEP_S" "${POLL[@]}"
  if [ "$i" -lt "$LOCAL_LOCKSTEP_RUNS" ]; then
    log "lockstep default.yaml --drive local, ${LOCKSTEP_S} s simulated (run $((i + 1)) of $LOCAL_LOCKSTEP_RUNS)"
    launch "lockstep_local$i" "$DEFAULT" "$((DOMAIN_BASE + 3))" "$LOCKSTEP_S" --drive local "${POLL[@]}"
  fi
done
log "ddsperf ping/pong, ${DDSPERF_S} s (after)"
ddsperf_pair ddsperf_after "$((DOMAIN_BASE + 1))" "$DDSPERF_S"
log "lockstep default.yaml with every process on CPU 0, ${LOCKSTEP_S} s simulated"
launch lockstep_one_cpu "$DEFAULT" "$((DOMAIN_BASE + 2))" "$LOCKSTEP_S" --cpus 0 "${POLL[@]}"
if [ "$EXTRA_DDSPERF_S" -gt 0 ]; then
  log "ddsperf ping/pong with waitsets, ${EXTRA_DDSPERF_S} s"
  ddsperf_pair ddsperf_waitset "$((DOMAIN_BASE + 2))" "$EXTRA_DDSPERF_S" waitset
  log "ddsperf ping/pong pinned to one vCPU, then to two, ${EXTRA_DDSPERF_S} s each"
  ddsperf_pair ddsperf_same_cpu "$((DOMAIN_BASE + 2))" "$EXTRA_DDSPERF_S" - 0 0
  ddsperf_pair ddsperf_cross_cpu "$((DOMAIN_BASE + 2))" "$EXTRA_DDSPERF_S" - 0 1
fi
if [ "$PROFILE" = 1 ]; then
  log "lockstep default.yaml under perf stat (per-tick costs)"
  profile_lockstep "$((DOMAIN_BASE + 3))"
fi
if [ -n "$HOLD_PID" ]; then kill "$HOLD_PID" 2>/dev/null; wait "$HOLD_PID" 2>/dev/null; HOLD_PID=""; fi

# 3. realtime at 1, 2, 5, 10 kHz -----------------------------------------------
if [ -z "$CYCLICTEST" ]; then
  log "cyclictest not found (Debian package rt-tests): realtime runs without the machine's floor"
fi
d=$((DOMAIN_BASE + 4))
for rate in 1000 2000 5000 10000; do
  sub=()
  [ "$rate" = 10000 ] && sub=(--substeps 2)
  sc="$WORK/scenarios/default_${rate}hz.yaml"
  python3 "$TOOL" rate-scenario "$DEFAULT" "$sc" "$rate" "$RT_S" "${sub[@]}" || { record "rt_$rate" 2 "$sc"; continue; }
  log "realtime ${rate} Hz, ${RT_S} s"
  realtime "rt_$rate" "$sc" "$d" "$RT_S" "$rate" -
  if [[ " ${LOCAL_RT_RATES[*]} " == *" $rate "* ]]; then
    scl="$sc"
    if [ "$LOCAL_RT_S" != "$RT_S" ]; then
      scl="$WORK/scenarios/default_${rate}hz_local.yaml"
      python3 "$TOOL" rate-scenario "$DEFAULT" "$scl" "$rate" "$LOCAL_RT_S" "${sub[@]}" || { record "rt_local_$rate" 2 "$scl"; d=$((d + 1)); continue; }
    fi
    log "realtime ${rate} Hz --drive local, ${LOCAL_RT_S} s"
    realtime "rt_local_$rate" "$scl" "$d" "$LOCAL_RT_S" "$rate" - --drive local
  fi
  d=$((d + 1))
done
if [ "$QUICK" = 0 ]; then
  # The inner loop where it helps: bilateral_inner_loop.yaml (the thesis's
  # 500 Hz observers, local drives) at 1 kHz with its 0.1 ms inner loop and
  # without it (single-rate), both realtime.
  inner="$ROOT/scenarios/bilateral_inner_loop.yaml"
  grep -v '^inner_period_s:' "$inner" > "$WORK/scenarios/bilateral_single_rate.yaml"
  log "realtime 1000 Hz local drives, thesis observers, single-rate, ${RT_S} s"
  realtime rt_local_inner_n1 "$WORK/scenarios/bilateral_single_rate.yaml" "$d" "$RT_S" 1000 -
  log "realtime 1000 Hz local drives, thesis observers, 0.1 ms inner loop, ${RT_S} s"
  realtime rt_local_inner_n10 "$inner" "$d" "$RT_S" 1000 -
  log "realtime 1000 Hz with idle CPUs polling (--idle-latency-us 0), ${RT_S} s"
  realtime rt_1000_polling "$WORK/scenarios/default_1000hz.yaml" "$d" "$RT_S" 1000 - --idle-latency-us 0
  log "realtime 1000 Hz with every process on CPU 0, ${RT_S} s"
  realtime rt_1000_one_cpu "$WORK/scenarios/default_1000hz.yaml" "$d" "$RT_S" 1000 0
  # Two sites and teleop_link between their domains (d and d + 1; the
  # scaling runs below take them up again afterwards).
  log "realtime 1000 Hz through teleop_link (default_delayed.yaml), ${RT_S} s"
  realtime rt_1000_link "$ROOT/scenarios/default_delayed.yaml" "$d" "$RT_S" 1000 -
fi

# 4. scaling in n (lockstep) -------------------------------------------------
d=$((DOMAIN_BASE + 8))
for n in 2 3 4 8; do
  sc="$WORK/scenarios/scaling_n$n.yaml"
  python3 "$TOOL" scaling-scenario "$n" "$sc" "$SCALE_S" || { record "scale_$n" 2 "$sc"; continue; }
  for i in $(seq 0 $((SCALE_RUNS - 1))); do
    log "lockstep n=$n ($((n + 2)) processes), ${SCALE_S} s simulated (run $((i + 1)) of $SCALE_RUNS)"
    launch "scale_${n}_$i" "$sc" "$d" "$SCALE_S"
  done
  d=$((d + 1))
done

# 5. memory: realtime 1 kHz ----------------------------------------------------
log "realtime 1 kHz default.yaml, ${MEMORY_S} s (peak RSS)"
launch memory "$DEFAULT" "$((DOMAIN_BASE + 12))" "$MEMORY_S" --mode realtime

# results ------------------------------------------------------------------------
log "done; writing $OUT"
echo
qflag=()
[ "$QUICK" = 1 ] && qflag=(--quick)
python3 "$TOOL" assemble "$WORK" "$OUT" "${qflag[@]}" || FAILED=1
if [ -s "$WORK/failures.txt" ]; then
  echo
  echo "bench: some measurements failed:" >&2
  sed 's/^/  /' "$WORK/failures.txt" >&2
fi
exit "$FAILED"
