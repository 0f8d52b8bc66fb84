#!/usr/bin/env bash
# scripts/slurm/finetune.sbatch run as a plain script with one task's Slurm variables set by hand
# and srun replaced by a shim that runs its command: it trains (on the CPU here), its log gets the
# start summary and progress lines, and run again (a requeued job) it resumes the finished run
# instead of starting over.
set -euo pipefail
: "${TIMCLR:?}" "${TIMCLR_SOURCE_DIR:?}"
if ! "$TIMCLR" finetune --help >/dev/null 2>&1; then
  echo "skipped: this timclr has no learner commands (a TIMCLR_BUILD_LEARN=OFF build)"
  exit 0
fi
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
cd "$work"
"$TIMCLR" synth people --out people --images 16 --size 160x90 --seed 1 >/dev/null
"$TIMCLR" labels import --format ma --root people --out people.json >/dev/null
"$TIMCLR" labels relabel people.json --map ma-person --out person.json >/dev/null
"$TIMCLR" labels shards person.json --size 64 --out train >/dev/null
mkdir bin
cat > bin/srun <<'SH'
#!/bin/sh
while [ $# -gt 0 ]; do case "$1" in --*) shift ;; *) break ;; esac; done
exec "$@"
SH
chmod +x bin/srun
job() {
  PATH="$work/bin:$PATH" TIMCLR="$TIMCLR" TRAIN=train RUN=run DEVICE=cpu SLURM_PROCID=0 SLURM_NTASKS=1 \
    SLURM_LOCALID=0 SLURM_JOB_ID=123 SLURM_CPUS_PER_TASK=1 SLURM_JOB_NODELIST=localhost \
    bash "$TIMCLR_SOURCE_DIR/scripts/slurm/finetune.sbatch" --size 64 --width 0.125 --batch 4 --nominal-batch 4 \
    --epochs 20 --warmup-epochs 1 --max-steps 4 --threads 1 --log-every 0.001 > "$1" 2>&1
}
job first.log || { cat first.log; exit 1; }
for want in "data: train: 16 images" "steps: 4 (" "train: 1/4 steps  epoch 1/" "finetune: step 4 of 4, 4 run in "; do
  grep -qF "$want" first.log || { echo "first job's log lacks '$want':"; cat first.log; exit 1; }
done
[ -f run/checkpoint.pt ] && [ -f run/metrics.csv ] || { echo "no checkpoint or metrics.csv"; exit 1; }
job second.log || { cat second.log; exit 1; }
grep -qF "had finished (step 4 of 4): nothing left to train" second.log || { echo "requeue did not resume:"; cat second.log; exit 1; }
[ "$(wc -l < run/metrics.jsonl)" -eq 4 ] || { echo "the requeued job changed metrics.jsonl"; exit 1; }
echo "finetune.sbatch: trained 4 steps with progress in its log; the requeued job resumed the finished run"
