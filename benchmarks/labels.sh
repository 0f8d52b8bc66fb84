#!/usr/bin/env bash
# Import + relabel + split + export of ~100,000 MA boxes (annotation files only), seconds per stage.
set -euo pipefail
build=${TIMCLR_BUILD_DIR:-build}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
"$build/benchmarks/bench_labels" 100000 "$work"
