#!/usr/bin/env bash
# Checks that C++ sources are formatted as .clang-format says (clang-format 14, Debian 12's):
# the files given, or every tracked .cc/.h without arguments. Lists the files that are not and
# exits 1; `--fix [FILE...]` formats them in place.
set -euo pipefail
cd "$(dirname "$0")/.."
fmt="$(command -v clang-format-14 || command -v clang-format || true)"
[ -n "$fmt" ] || { echo "check_format: clang-format not found (apt-get install clang-format)" >&2; exit 1; }
fix=0
if [ "${1:-}" = "--fix" ]; then fix=1; shift; fi
if [ "$#" -gt 0 ]; then files=("$@"); else mapfile -t files < <(git ls-files '*.cc' '*.h'); fi
if [ "$fix" = 1 ]; then
  "$fmt" -i --style=file "${files[@]}"
  exit 0
fi
# One clang-format process over every file (seconds, not minutes): each place that differs is a
# "file:line:col: error: code should be clang-formatted" line; the files are listed once each.
out="$("$fmt" --style=file --dry-run --Werror "${files[@]}" 2>&1 || true)"
mapfile -t bad < <(printf '%s\n' "$out" | sed -n 's/^\([^:]*\):[0-9]*:[0-9]*: error: code should be clang-formatted.*/\1/p' | sort -u)
if [ "${#bad[@]}" -gt 0 ]; then
  echo "check_format: ${#bad[@]} of ${#files[@]} C++ files differ from .clang-format (run scripts/check_format.sh --fix):" >&2
  printf '  %s\n' "${bad[@]}" >&2
  exit 1
fi
if [ -n "$out" ]; then
  echo "check_format: clang-format failed:" >&2
  printf '%s\n' "$out" | head -20 >&2
  exit 1
fi
echo "check_format: ${#files[@]} C++ files formatted as .clang-format says"
