#!/bin/sh
# teleop-service PROGRAM — starts one teleop process (plant_sim, master_node,
# slave_node, function_coordinator) from the environment of its systemd unit
# teleop-PROGRAM@INSTANCE.service, which reads /etc/teleop/INSTANCE.env
# (docs/deploy.md; an example is share/teleop/systemd/site.env.example):
#
#   SCENARIO      a scenario file, or the name of an installed one (default)
#   PROFILE       a Cyclone DDS XML file, or the name of an installed one
#                 (two-host; loopback for a single host)
#   MODE          realtime (default) or lockstep
#   SYSTEM_ID     the system id (DDS partition teleop.<id>), default "default"
#   DOMAIN        the DDS domain id, default 0
#   SECURITY_DIR  the directory make-pki.sh wrote, or "none" to run without
#                 DDS Security (required: an unset SECURITY_DIR is an error,
#                 never a silent fall-back to an unsecured system)
#   PLANT_MANIPULATORS  plant_sim only: the manipulators this site simulates
#                       (e.g. master), default all
#   NODE_DRIVE    the nodes only: their drive instead of the scenario's
#                 (local: the node simulates its manipulator and releases the
#                 site's ticks itself; then the site runs no plant_sim)
#   TELEOP_ARGS   more options for every process (split at spaces)
#   plus what the profile reads: TELEOP_DDS_INTERFACE or TELEOP_DDS_ADDRESS,
#   TELEOP_PEER_MASTER, TELEOP_PEER_SLAVE (deploy/cyclonedds/two-host.xml).
#
# The JSON report goes to $STATE_DIRECTORY/INSTANCE.PROGRAM.json (systemd's
# StateDirectory, /var/lib/teleop).
set -eu

bindir="@TELEOP_BINDIR@"
datadir="@TELEOP_DATADIR@"

die() { echo "teleop-service: $*" >&2; exit 2; }

[ $# -eq 1 ] || die "usage: teleop-service PROGRAM"
prog=$1
case "$prog" in
  plant_sim|master_node|slave_node|function_coordinator) ;;
  *) die "unknown program '$prog' (plant_sim, master_node, slave_node, function_coordinator)" ;;
esac
instance=${TELEOP_INSTANCE:-$prog}

# A name without '/' is an installed file.
resolve() {  # value dir suffix what
  case "$1" in
    */*) [ -f "$1" ] || die "$4 $1 does not exist"; echo "$1" ;;
    *) f="$2/${1%"$3"}$3"; [ -f "$f" ] || die "no installed $4 '$1' ($f)"; echo "$f" ;;
  esac
}
scenario=$(resolve "${SCENARIO:-default}" "$datadir/scenarios" .yaml scenario)
profile=$(resolve "${PROFILE:-two-host}" "$datadir/cyclonedds" .xml profile)

[ -n "${SECURITY_DIR:-}" ] ||
  die "SECURITY_DIR is not set in /etc/teleop/$instance.env: the directory make-pki.sh wrote, or none"

set -- "$scenario" \
  --mode "${MODE:-realtime}" \
  --system-id "${SYSTEM_ID:-default}" \
  --domain "${DOMAIN:-0}" \
  --dds-config "$profile"
if [ "$SECURITY_DIR" != none ]; then
  set -- "$@" --security "$SECURITY_DIR"
  # For a profile with its own Security element (secure.xml); the
  # --security option's fragment takes precedence anyway.
  export TELEOP_SECURITY_DIR="$SECURITY_DIR" TELEOP_IDENTITY="$prog"
fi
if [ -n "${STATE_DIRECTORY:-}" ]; then
  set -- "$@" --report "${STATE_DIRECTORY%%:*}/$instance.$prog.json"
fi
if [ "$prog" = plant_sim ] && [ -n "${PLANT_MANIPULATORS:-}" ]; then
  set -- "$@" --manipulators "$PLANT_MANIPULATORS"
fi
case "$prog" in
  master_node|slave_node) [ -z "${NODE_DRIVE:-}" ] || set -- "$@" --drive "$NODE_DRIVE" ;;
esac
# shellcheck disable=SC2086  # TELEOP_ARGS is a list of options
exec "$bindir/$prog" "$@" ${TELEOP_ARGS:-}
