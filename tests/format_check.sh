#!/usr/bin/env bash
# format_check.sh [SOURCE_DIR]
#
# Every C++ source of the project (*.cpp, *.hpp tracked by git; outside a git
# work tree, every such file not under a build directory) must be as
# clang-format makes it with the root .clang-format. Lists the files that
# differ and exits 1; `clang-format -i FILE...` fixes them.
#
# The configuration is written for clang-format 14 (Debian 12's; installed by
# deploy/install-deps.sh): another major version formats some constructs
# differently, so the check is skipped there, as it is without clang-format
# (exit 77, ctest: skipped). CLANG_FORMAT names another binary.
set -euo pipefail
src=${1:-$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)}
clang_format=${CLANG_FORMAT:-clang-format}
want_major=14

skip() { echo "SKIP: $*"; exit 77; }
command -v "$clang_format" >/dev/null 2>&1 || skip "$clang_format not found (apt-get install clang-format)"
version=$("$clang_format" --version 2>/dev/null) || skip "$clang_format --version failed"
major=$(sed -n 's/.*clang-format version \([0-9][0-9]*\)\..*/\1/p' <<< "$version")
[ "$major" = "$want_major" ] || skip "$version: .clang-format is written for clang-format $want_major"

cd "$src"
[ -f .clang-format ] || { echo "FAIL: no .clang-format in $src" >&2; exit 1; }
if git rev-parse --is-inside-work-tree >/dev/null 2>&1; then
  mapfile -t files < <(git ls-files '*.cpp' '*.hpp')
else
  mapfile -t files < <(find . \( -name 'build*' -o -name '.git' \) -prune -o \
                         -type f \( -name '*.cpp' -o -name '*.hpp' \) -print | sed 's|^\./||' | sort)
fi
[ ${#files[@]} -gt 0 ] || { echo "FAIL: no C++ sources found in $src" >&2; exit 1; }

bad=()
for f in "${files[@]}"; do
  [ -f "$f" ] || continue  # deleted in the work tree, not yet in the index
  if ! "$clang_format" --style=file --dry-run --Werror "$f" >/dev/null 2>&1; then
    bad+=("$f")
  fi
done
if [ ${#bad[@]} -gt 0 ]; then
  echo "FAIL: ${#bad[@]} of ${#files[@]} files are not formatted as .clang-format says ($version):"
  printf '  %s\n' "${bad[@]}"
  echo "fix: clang-format -i ${bad[*]}"
  exit 1
fi
echo "ok: ${#files[@]} files formatted as .clang-format says ($version)"
