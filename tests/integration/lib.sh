# shellcheck shell=bash
# Sourced by the integration scripts: how they end. Exit 77 is what ctest
# reports as skipped (SKIP_RETURN_CODE in CMakeLists.txt).
skip() { echo "SKIP: $*"; exit 77; }
fail() { echo "FAIL: $*" >&2; exit 1; }
# need COMMAND WHY: skip (saying WHY) unless COMMAND is on PATH.
need() { command -v "$1" >/dev/null 2>&1 || skip "$2"; }
