# shellcheck shell=bash
# Sourced by the integration scripts: how they end. Exit 77 is what ctest
# reports as skipped (SKIP_RETURN_CODE in CMakeLists.txt).
skip() { echo "SKIP: $*"; exit 77; }
fail() { echo "FAIL: $*" >&2; exit 1; }
# need COMMAND WHY: skip (saying WHY) unless COMMAND is on PATH.
need() { command -v "$1" >/dev/null 2>&1 || skip "$2"; }
# loopback_config SRC DOMAIN FILE: the loopback profile for DOMAIN in FILE.
loopback_config() { sed "s/id=\"any\"/id=\"$2\"/" "$1/deploy/cyclonedds/loopback.xml" > "$3"; }
# start_recorder BUILD DIR SCENARIO ARGS...: teleop_record into DIR/rec (its
# output in DIR/record.out and .log), in the background; returns once it
# printed its ready line ('teleop_record: recording ...'), with REC_PID set.
start_recorder() {
  local build=$1 dir=$2 scen=$3
  shift 3
  "$build/tools/teleop_record/teleop_record" "$scen" --out "$dir/rec" "$@" --no-plot -q \
    > "$dir/record.out" 2> "$dir/record.log" &
  REC_PID=$!
  for _ in $(seq 300); do
    grep -q '^teleop_record: recording ' "$dir/record.out" && return 0
    kill -0 "$REC_PID" 2>/dev/null || fail "teleop_record exited before it was ready"
    sleep 0.1
  done
  fail "teleop_record never became ready"
}
# expect2 WANT COMMAND...: COMMAND must exit 2 (bad input) saying WANT (its
# output in $work/err.log).
expect2() {
  local want=$1
  shift
  set +e
  "$@" > "$work/err.log" 2>&1
  local rc=$?
  set -e
  [ $rc -eq 2 ] || { cat "$work/err.log"; fail "exit $rc, expected 2: $*"; }
  grep -qF -- "$want" "$work/err.log" || { cat "$work/err.log"; fail "no '$want' in: $*"; }
  echo "ok: $want"
}
