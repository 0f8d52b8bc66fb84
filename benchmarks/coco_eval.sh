#!/usr/bin/env bash
# `timclr eval coco` beside the numpy reference on 5,000 images x 10 boxes (seconds, and the
# agreement of the 12 numbers).
set -euo pipefail
here=$(dirname "$0")
/usr/bin/python3 "$here/coco_eval_vs_python.py" "$@"
