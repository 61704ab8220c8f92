#!/usr/bin/env bash
# record_standalone.sh BUILD_DIR SOURCE_DIR DOMAIN
# teleop_record records a lockstep run whose four processes were started on
# their own, as on two sites: its trace equals the in-process run byte for
# byte and its summary says the recording is complete.
set -euo pipefail
build=$1 src=$2 domain=$3
scen="$src/scenarios/default.yaml"
duration=2
work=$(mktemp -d "${TMPDIR:-/tmp}/teleop-it-record_standalone.XXXXXX")
pids=()
cleanup() {
  local rc=$?
  for p in "${pids[@]}"; do kill "$p" 2>/dev/null || true; done
  for p in "${pids[@]}"; do wait "$p" 2>/dev/null || true; done
  if [ $rc -ne 0 ]; then
    echo "--- record_standalone failed (rc=$rc); logs:" >&2
    for f in "$work"/*.log; do [ -f "$f" ] && { echo "== $f" >&2; tail -n 15 "$f" >&2; }; done
  fi
  rm -rf "$work"
}
trap cleanup EXIT
# shellcheck source=lib.sh
. "$(dirname "${BASH_SOURCE[0]}")/lib.sh"

cfg="$work/cyclonedds.xml"
loopback_config "$src" "$domain" "$cfg"
common=(--domain "$domain" --dds-config "$cfg" --duration "$duration" --startup-timeout 60)

"$build/tools/teleop_sim/teleop_sim" "$scen" --out "$work/sim" --duration "$duration" --no-plot -q

start_recorder "$build" "$work" "$scen" "${common[@]}"
rec=$REC_PID
pids+=("$rec")

declare -A name_of
for name in plant_sim master_node slave_node function_coordinator; do
  extra=()
  case $name in plant_sim | function_coordinator) extra=(--expect-recorder) ;; esac
  "$build/$name/$name" "$scen" "${common[@]}" "${extra[@]}" > "$work/$name.log" 2>&1 &
  name_of[$!]=$name
  pids+=($!)
done
name_of[$rec]=teleop_record
# Every process, teleop_record included, must exit 0; the first that does
# not ends the test at once.
for _ in "${!name_of[@]}"; do
  set +e
  wait -n -p done_pid "${!name_of[@]}"
  rc=$?
  set -e
  [ $rc -eq 0 ] || fail "${name_of[$done_pid]} exited with $rc"
done

cmp "$work/sim/trace.csv" "$work/rec/trace.csv" || fail "the recorded trace differs from the in-process trace"
complete=$(python3 -c "import json,sys; print(json.load(open(sys.argv[1]))['complete'])" "$work/rec/summary.json")
[ "$complete" = True ] || fail "summary.json: complete is $complete"
rows=$(($(wc -l < "$work/rec/trace.csv") - 1))
echo "record_standalone: $rows ticks recorded by teleop_record, identical to the in-process run"
