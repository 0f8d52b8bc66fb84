#!/usr/bin/env bash
# A study's settings are checked when it is planned, before any step runs: a mistyped setting
# (a verb's flag, a study field) fails `study run --dry-run` naming the field, the verb and the
# nearest name; a dry run needs no --out and ends with an estimate per step kind.
set -euo pipefail
: "${TIMCLR:?}" "${TIMCLR_SOURCE_DIR:?}"
# `timclr study` needs no libtorch, but its training steps run in timclr-learn.
if ! "$TIMCLR" learn options >/dev/null 2>&1; then
  echo "skipped: this timclr has no learner commands (a TIMCLR_BUILD_LEARN=OFF build)"
  exit 0
fi
study="$TIMCLR_SOURCE_DIR/tests/data/study/tiny.json"
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
cd "$work"
expect_fail() {  # NAME TEXT... -- ARGS...
  local name=$1 texts=()
  shift
  while [ "$1" != -- ]; do texts+=("$1"); shift; done
  shift
  if "$TIMCLR" "$@" >"$name.log" 2>&1; then
    echo "$name: expected a failure"; cat "$name.log"; exit 1
  fi
  for t in "${texts[@]}"; do
    grep -qF -- "$t" "$name.log" || { echo "$name: no '$t' in:"; cat "$name.log"; exit 1; }
  done
}

# 1. A dry run without --out: the commands under STUDY_DIR, every setting parsed, an estimate.
"$TIMCLR" study run "$study" --dry-run >dry.log 2>&1 || { cat dry.log; exit 1; }
grep -q "STUDY_DIR/steps/" dry.log
grep -q "every command's settings parse" dry.log
grep -q "^estimate for the " dry.log
grep -Eq "^  pretrain +[0-9]+ steps  [0-9]+:[0-9]{2}:[0-9]{2}  \(reference: " dry.log
grep -Eq "^  total +[0-9]+:[0-9]{2}:[0-9]{2}" dry.log
test ! -e STUDY_DIR  # nothing written

# 2. A flag a verb does not take: named at plan time, against the verb's declared options
# (liblearn/study/step_contract.hpp), with the study field and the nearest name.
expect_fail typo "pretrain.max_steps: timclr pretrain has no option --max_steps" "(did you mean '--max-steps'?)" \
  -- study run "$study" --dry-run --set pretrain.max_steps=5
# A prefix the verb's flag parser would take as an abbreviation is refused too.
expect_fail prefix "arms[0].finetune.max-step: timclr finetune has no option --max-step" -- \
  study run "$study" --dry-run --set arms.scratch.finetune.max-step=5
expect_fail sampels "timclr synth ntu" "sampels" "(did you mean '--samples'?)" -- \
  study run "$study" --out "$work/out" --set data.pairs.synth.sampels=3
test ! -e "$work/out/steps"  # failed before the first step

# 3. A study field that is not one: the field, the nearest, the list.
expect_fail cache "data.pairs.cache: unknown field" "the fields are synth, index, build" -- \
  study run "$study" --dry-run --set data.pairs.cache=x

# 4. A run needs --out; a value of the wrong type is a parse error of its verb.
expect_fail noout "--out STUDY_DIR is required" -- study run "$study"
expect_fail badvalue "finetune" "max-steps" -- study run "$study" --dry-run --set finetune.max-steps=lots
# 5. The training steps' command lines are parsed by timclr-learn (`timclr study` holds no learner
# verb): `timclr learn check` answers for each, naming the verb and the nearest flag.
printf '%s' '[["finetune","--data","d","--out","o","--max-stepz","5"],["pretrain","--shards","s","--out","o"],["nosuch"]]' |
  "$TIMCLR" learn check >check.json
/usr/bin/python3 - check.json <<'PY'
import json, sys
r = json.load(open(sys.argv[1]))
assert [x["outcome"] for x in r] == ["refused", "parses", "no_verb"], r
assert r[0]["verb"] == "timclr finetune" and "did you mean '--max-steps'" in r[0]["error"], r[0]
PY
echo "study plan checks: ok"
