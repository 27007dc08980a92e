#!/bin/bash
# demogym evaluate as a Slurm job array: task I of N runs shard I/N of a
# random:EPISODES,SEED execution protocol (episode k seeded SEED + k as in the
# whole protocol) with its own embedded server into
# $DEMOGYM_OUT/evaluation-I.json. merge.sbatch with DEMOGYM_MERGE=evaluations,
# queued afterok, sums the parts into $DEMOGYM_OUT/evaluation.json (evaluate
# --json's object: every episode in order, successes, rate, Wilson interval).
# grid36 is 36 episodes in one request: run it as one job, not an array.
#
#   DEMOGYM_OUT=/shared/eval1 DEMOGYM_POLICY=/shared/t1.json \
#     DEMOGYM_PROTOCOL=random:1000,7 sbatch --array=0-9 scripts/slurm/evaluate.sbatch
#   (scripts/slurm/submit.sh evaluate does this and queues the sum)
#
# Parameters (environment): DEMOGYM_OUT, DEMOGYM_BIN as in collect.sbatch;
#   DEMOGYM_ENV [CartPoleSwingUp-v0]; DEMOGYM_POLICY P.json, or DEMOGYM_TEACHER T
#   DEMOGYM_PROTOCOL [random:100,7]  DEMOGYM_EVALUATE_ARGS e.g. "--sensor-noise-deg 1" []
#   DEMOGYM_SHARDS N [the array's task count]
# A requeued task runs its episodes again (evaluate has no journal) and
# writes the same part, atomically.
#SBATCH --job-name=demogym-evaluate
#SBATCH --array=0-3
#SBATCH --cpus-per-task=2
#SBATCH --output=demogym-%x-%A_%a.out
#SBATCH --open-mode=append
#SBATCH --requeue
set -euo pipefail

die() { echo "evaluate.sbatch: $*" >&2; exit 1; }
[ -n "${SLURM_ARRAY_TASK_ID:-}" ] || die "submit as an array: sbatch --array=0-(N-1) evaluate.sbatch"
bin="${DEMOGYM_BIN:-$(command -v demogym || echo "${SLURM_SUBMIT_DIR:-$PWD}/build/bin/demogym")}"
[ -x "$bin" ] || die "no demogym binary at '$bin': set DEMOGYM_BIN (a path every node sees)"
out="${DEMOGYM_OUT:-${SLURM_SUBMIT_DIR:-$PWD}/demogym-out}"
mkdir -p "$out"

index="$SLURM_ARRAY_TASK_ID"
shards="${DEMOGYM_SHARDS:-${SLURM_ARRAY_TASK_COUNT:-}}"
if [ -z "$shards" ] || [ "$index" -ge "$shards" ]; then
  die "task $index is outside DEMOGYM_SHARDS=$shards (the array must be 0-(N-1))"
fi
if [ -n "${DEMOGYM_POLICY:-}" ]; then
  who=(--policy "$DEMOGYM_POLICY")
elif [ -n "${DEMOGYM_TEACHER:-}" ]; then
  who=(--teacher "$DEMOGYM_TEACHER")
else
  die "set DEMOGYM_POLICY (a policy .json) or DEMOGYM_TEACHER"
fi

threads=()
if [ -n "${SLURM_CPUS_PER_TASK:-}" ] && "$bin" evaluate --help 2>&1 | grep -q -- '--threads'; then
  threads=(--threads "$SLURM_CPUS_PER_TASK")
fi

read -ra extra <<<"${DEMOGYM_EVALUATE_ARGS:-}"  # a list of flags
set -x
exec "$bin" evaluate "${DEMOGYM_ENV:-CartPoleSwingUp-v0}" "${who[@]}" \
  --protocol "${DEMOGYM_PROTOCOL:-random:100,7}" "${extra[@]}" "${threads[@]}" \
  --shard "$index/$shards" --out "$out/evaluation-$index.json"
