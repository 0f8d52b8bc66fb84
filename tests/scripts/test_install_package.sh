#!/usr/bin/env bash
# `cmake --install` of the build tree, then a separate project finds it with find_package(timclr).
set -euo pipefail
: "${TIMCLR_BUILD_DIR:?}" "${TIMCLR_SOURCE_DIR:?}"
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
cmake --install "$TIMCLR_BUILD_DIR" --prefix "$work/prefix" >/dev/null
test -x "$work/prefix/bin/timclr"
test -f "$work/prefix/include/libdata/ntu/sample_id.hpp"
test -f "$work/prefix/lib/cmake/timclr/timclrConfig.cmake" || test -f "$work/prefix/lib/x86_64-linux-gnu/cmake/timclr/timclrConfig.cmake"
cmake -S "$TIMCLR_SOURCE_DIR/tests/scripts/consumer" -B "$work/build" -DCMAKE_PREFIX_PATH="$work/prefix" \
  -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build "$work/build" >/dev/null
out=$("$work/build/consumer")
echo "$out"
[ "$out" = "timclr 0.1.0 S001C002 960.0 540.0" ]
