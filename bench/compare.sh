#!/usr/bin/env bash
# compare.sh OLD_BUILD NEW_BUILD [ROUNDS] [DOMAIN]
#
# Alternating runs of two builds of this project on default.yaml, for the
# "before and after" figures of docs/performance.md. Each round runs, for
# OLD then NEW:
#   sim       teleop_sim, 60 s simulated: ticks/s (wall);
#   lockstep  teleop_launch lockstep 2 s and 6 s simulated under `perf stat`
#             (if available): ticks/s of the 6 s run and, from the
#             difference of the two, CPU, context switches and system calls
#             per tick over all processes;
#   realtime  teleop_launch realtime 1 kHz, 10 s: latency p50 / p99 and the
#             deadline-miss fraction; for a build that has --idle-latency-us
#             once more with 0 (idle CPUs polling).
# Build an older commit with e.g.
#   git worktree add /tmp/old 560514e && cmake -S /tmp/old -B /tmp/old/build -G Ninja \
#     -DCMAKE_BUILD_TYPE=Release && ninja -C /tmp/old/build
set -uo pipefail
[ $# -ge 2 ] || { sed -n 2,16p "$0" >&2; exit 2; }
old=$1 new=$2 rounds=${3:-3} domain=${4:-180}
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
scenario="$root/scenarios/default.yaml"
work="$(mktemp -d "${TMPDIR:-/tmp}/teleop-compare.XXXXXX")"
trap 'rm -rf "$work"' EXIT
for b in "$old" "$new"; do
  [ -x "$b/tools/teleop_launch/teleop_launch" ] || { echo "compare: no teleop_launch in $b" >&2; exit 2; }
done
have_perf=0
perf stat -e task-clock,context-switches,raw_syscalls:sys_enter -x, -o /dev/null true 2>/dev/null && have_perf=1

field() {  # FILE KEY: a number from a JSON file
  python3 -c 'import json,sys; v=json.load(open(sys.argv[1])).get(sys.argv[2]); print("-" if v is None else round(v, 4))' "$1" "$2"
}
launch() {  # BUILD OUT SECONDS [args]
  local b=$1 out=$2 secs=$3
  shift 3
  "$b/tools/teleop_launch/teleop_launch" "$scenario" --domain "$domain" --duration "$secs" \
    --no-plot -q --force --out "$out" "$@" >/dev/null 2>&1
}

for r in $(seq 1 "$rounds"); do
  for label in old new; do
    b=$old
    [ "$label" = new ] && b=$new
    "$b/tools/teleop_sim/teleop_sim" "$scenario" --no-plot -q --force --out "$work/sim" >/dev/null 2>&1
    echo "round $r $label sim       ticks/s $(field "$work/sim/summary.json" ticks_per_second)"
    if [ "$have_perf" = 1 ]; then
      for d in 2 6; do
        perf stat -e task-clock,context-switches,raw_syscalls:sys_enter -x, -o "$work/perf$d.txt" \
          "$b/tools/teleop_launch/teleop_launch" "$scenario" --domain "$domain" --duration "$d" \
          --no-plot -q --force --out "$work/ls$d" >/dev/null 2>&1
      done
      python3 - "$work" "$r" "$label" <<'PY'
import csv, json, sys
w, r, label = sys.argv[1:]
def load(d):
    return {row[2]: float(row[0]) for row in csv.reader(open(f"{w}/perf{d}.txt"))
            if len(row) > 3 and not row[0].startswith("#") and row[0][0].isdigit()}
a, b = load(2), load(6)
ticks = 4000  # 6 s minus 2 s at 1 kHz
tps = json.load(open(f"{w}/ls6/summary.json"))["ticks_per_second"]
print(f"round {r} {label} lockstep  ticks/s {tps:.0f}  per tick: cpu "
      f"{1e3 * (b['task-clock'] - a['task-clock']) / ticks:.1f} us, context switches "
      f"{(b['context-switches'] - a['context-switches']) / ticks:.1f}, syscalls "
      f"{(b['raw_syscalls:sys_enter'] - a['raw_syscalls:sys_enter']) / ticks:.1f}")
PY
    else
      launch "$b" "$work/ls6" 6
      echo "round $r $label lockstep  ticks/s $(field "$work/ls6/summary.json" ticks_per_second) (no perf: no per-tick costs)"
    fi
    modes=(default)
    "$b/tools/teleop_launch/teleop_launch" --help 2>/dev/null | grep -q -- --idle-latency-us && modes+=(polling)
    for m in "${modes[@]}"; do
      extra=()
      [ "$m" = polling ] && extra=(--idle-latency-us 0)
      launch "$b" "$work/rt" 10 --mode realtime "${extra[@]}"
      p="$work/rt/logs/plant_sim.json"
      echo "round $r $label realtime  $m: p50 $(field "$p" latency_p50_us) us, p99 $(field "$p" latency_p99_us) us, misses $(field "$p" deadline_miss_fraction)"
    done
  done
done
