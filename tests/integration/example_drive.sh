#!/usr/bin/env bash
# example_drive.sh BUILD_DIR SOURCE_DIR DOMAIN
# The example drive in a realtime run, as a user's drive would be: the slave
# on example_drive_node with the example serial drive and its simulated
# device (the scenario slave's mass and friction, no obstacle), the master
# on a local drive, the coordinator and teleop_record, each started on its
# own. Every process exits 0, the slave's drive has no fault that braked it,
# and the slave follows the master (position error RMS within 1 % of the
# master's motion: the device answers with the encoder of the period before).
set -euo pipefail
build=$1 src=$2 domain=$3
scen="$src/scenarios/default.yaml"
duration=3
work=$(mktemp -d "${TMPDIR:-/tmp}/teleop-it-example_drive.XXXXXX")
pids=()
cleanup() {
  local rc=$?
  for p in "${pids[@]}"; do kill "$p" 2>/dev/null || true; done
  for p in "${pids[@]}"; do wait "$p" 2>/dev/null || true; done
  if [ $rc -ne 0 ]; then
    echo "--- example_drive failed (rc=$rc); logs:" >&2
    for f in "$work"/*.log; do [ -f "$f" ] && { echo "== $f" >&2; tail -n 15 "$f" >&2; }; done
  fi
  rm -rf "$work"
}
trap cleanup EXIT
# shellcheck source=lib.sh
. "$(dirname "${BASH_SOURCE[0]}")/lib.sh"

cfg="$work/cyclonedds.xml"
loopback_config "$src" "$domain" "$cfg"
common=(--domain "$domain" --dds-config "$cfg" --duration "$duration" --startup-timeout 60 --mode realtime)

start_recorder "$build" "$work" "$scen" "${common[@]}"
rec=$REC_PID
pids+=("$rec")

declare -A name_of
start() {  # name command...
  local name=$1
  shift
  "$@" > "$work/$name.log" 2>&1 &
  name_of[$!]=$name
  pids+=($!)
}
start function_coordinator "$build/function_coordinator/function_coordinator" "$scen" "${common[@]}" \
  --expect-recorder
start master_node "$build/master_node/master_node" "$scen" "${common[@]}" --drive local \
  --expect-recorder --report "$work/master.json"
start example_drive_node "$build/drive/example_drive_node" "$scen" "${common[@]}" --drive example \
  --drive-arg device=sim --drive-arg mass_kg=0.2 --drive-arg viscous_Ns_per_m=0.5 \
  --expect-recorder --report "$work/slave.json"
name_of[$rec]=teleop_record
for _ in "${!name_of[@]}"; do
  set +e
  wait -n -p done_pid "${!name_of[@]}"
  rc=$?
  set -e
  [ $rc -eq 0 ] || fail "${name_of[$done_pid]} exited with $rc"
done
pids=()
python3 - "$work" <<'PY'
import json, sys
w = sys.argv[1]
slave = json.load(open(w + "/slave.json"))
summary = json.load(open(w + "/rec/summary.json"))
print("example drive: %d ticks, %d not observed (a transfer failed), faults: %s; misses %.3f %%, "
      "release to actuation p50 %.1f us"
      % (slave["ticks"], slave["drive_comm_fault_ticks"], slave["drive_faults"],
         100 * slave["deadline_miss_fraction"], slave["latency_p50_us"]))
assert slave["drive"] == "example", slave["drive"]
assert slave["drive_fault_ticks"] == 0, "the drive braked for a fault: %s" % slave["drive_faults"]
assert slave["drive_comm_fault_ticks"] <= 0.01 * slave["ticks"], "too many failed transfers"
e, m = summary["position_error_rms_m"], summary["master_motion_p2p_m"]
print("position error rms %.1f um of master motion %.1f mm (%.3f %%)" % (1e6 * e, 1e3 * m, 100 * e / m))
assert summary["finite"]
assert e <= 0.01 * m, "the slave does not follow"
PY
