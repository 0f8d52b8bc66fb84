#!/usr/bin/env bash
# The short form of scripts/chaos-learn: hostile weight files, damaged and edited checkpoints and
# option values against the learner side; every case must end with status 1 and a message naming
# its cause, under 512 MiB of peak RSS, leaving no file behind.
set -euo pipefail
: "${TIMCLR:?}" "${TIMCLR_SOURCE_DIR:?}"
if ! "$TIMCLR" pretrain --help >/dev/null 2>&1; then
  echo "skipped: this timclr has no learner commands (a TIMCLR_BUILD_LEARN=OFF build)"
  exit 0
fi
"$TIMCLR_SOURCE_DIR/scripts/chaos-learn" --quick --timclr "$TIMCLR" --rss-mib 512
