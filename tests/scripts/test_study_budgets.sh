#!/usr/bin/env bash
# Label budgets, the frozen probe and the report's new parts through `timclr study run` on the
# tiny study: every arm at 4 images and at the whole train split, a probe arm that trains
# frozen, val scored every 2 steps. The report has the budget table, budgets.png and val.png;
# the budget shards hold their N images; the probe's run recorded --freeze encoder.
set -euo pipefail
: "${TIMCLR:?}" "${TIMCLR_SOURCE_DIR:?}"
# `timclr study` needs no libtorch, but its training steps run in timclr-learn.
if ! "$TIMCLR" learn options >/dev/null 2>&1; then
  echo "skipped: this timclr has no learner commands (a TIMCLR_BUILD_LEARN=OFF build)"
  exit 0
fi
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
py=/usr/bin/python3
"$py" - "$TIMCLR_SOURCE_DIR/tests/data/study/tiny.json" "$work/study.json" <<'PY'
import json, sys
s = json.load(open(sys.argv[1]))
s["name"] = "tiny-budgets"
s["data"]["people"]["train-images"] = [4, "all"]
s["finetune"]["val-every"] = 2
s["arms"].append({"name": "probe", "label": "frozen TimCLR", "pretrain": {"learner": "timclr"},
                  "finetune": {"freeze": "encoder"}, "train-images": "all", "baseline": "rgb"})
json.dump(s, open(sys.argv[2], "w"))
PY
"$TIMCLR" study run "$work/study.json" --out "$work/out" --threads 1 --bootstrap 40 > "$work/log" 2>&1 ||
  { tail -40 "$work/log"; exit 1; }
for f in report.md report.json budgets.png val.png; do test -s "$work/out/$f" || { echo "no $f"; exit 1; }; done
grep -q '^## ΔAP against the baseline per label budget' "$work/out/report.md"
grep -q '| timclr | ' "$work/out/report.md"
"$py" - "$work/out" <<'PY'
import json, os, sys
out = sys.argv[1]
r = json.load(open(os.path.join(out, "report.json")))
arms = {a["name"]: a for a in r["arms"]}
assert set(arms) == {"scratch@4", "scratch@all", "rgb@4", "rgb@all", "timclr@4", "timclr@all", "probe@all"}, set(arms)
assert arms["timclr@4"]["vs_baseline"]["arm"] == "scratch@4"
assert arms["probe@all"]["vs_baseline"]["arm"] == "rgb@all"
assert r["train_images"] > 4
assert "val_curve" in arms["timclr@4"], arms["timclr@4"].keys()
plan = json.load(open(os.path.join(out, "plan.json")))
steps = {s["key"]: s for s in plan["steps"]}
budget = [s for s in plan["steps"] if s["kind"] == "budget"]
assert len(budget) == 1 and budget[0]["config"]["train-images"] == 4, budget
store = plan["store"]
m = json.load(open(os.path.join(store, budget[0]["key"], "train", "manifest.json")))
assert m["images"] == 4 and m["budget"] == {"images": 4, "order_seed": 0}, m
# The probe's finetune ran frozen.
probe_eval = next(a for a in plan["arms"] if a["name"] == "probe@all")["runs"][0]["eval"]
inputs = {i["name"]: i["step"] for i in steps[probe_eval]["inputs"]}  # plan.json names each input
ft = steps[inputs["finetune"]]
cfg = json.load(open(os.path.join(store, ft["key"], "run", "config.json")))
assert cfg["freeze"] == "encoder", cfg["freeze"]
print("budgets, probe and curves: ok")
PY
