#!/usr/bin/env bash
# Fails when a C++ file git tracks is not as clang-format (.clang-format) writes it; lists them.
# Usage: scripts/format_check.sh   (CI runs it; `clang-format -i FILE` mends one)
set -euo pipefail
cd "$(dirname "$0")/.."
command -v clang-format >/dev/null || { echo "format_check: clang-format not found" >&2; exit 2; }
mapfile -t files < <(git ls-files '*.cpp' '*.h')
bad=()
for f in "${files[@]}"; do
  clang-format --dry-run --Werror "$f" >/dev/null 2>&1 || bad+=("$f")
done
if [ ${#bad[@]} -gt 0 ]; then
  printf 'format_check: not clang-formatted: %s\n' "${bad[@]}" >&2
  exit 1
fi
echo "format_check: ${#files[@]} files clang-formatted"
