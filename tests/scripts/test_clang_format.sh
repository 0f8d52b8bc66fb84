#!/usr/bin/env bash
# The sources follow the committed .clang-format (clang-format --dry-run -Werror is clean).
set -euo pipefail
cd "${TIMCLR_SOURCE_DIR:?}"
if ! command -v clang-format >/dev/null; then
  echo "clang-format is not installed (scripts/setup installs it)" >&2
  exit 1
fi
mapfile -t files < <(git ls-files '*.cpp' '*.hpp' 2>/dev/null || find libdata liblearn tools tests benchmarks -name '*.[ch]pp')
clang-format --dry-run -Werror "${files[@]}"
echo "clang-format: ${#files[@]} files clean"
