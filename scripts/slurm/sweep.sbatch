#!/bin/bash
# An experiment over K seeds as a Slurm job array: task I runs seed I of K
# (`demogym experiment NAME --seeds K --seed-index I`, its collection and
# training seeded s = S + 1000 I as in `--seeds K`) with its own embedded
# server into $DEMOGYM_OUT/seed_<s>/. merge.sbatch with DEMOGYM_MERGE=experiments,
# queued afterok, writes the summary over the seeds (median, range, Wilson
# interval) to $DEMOGYM_OUT/summary.json: the layout of `--seeds K` on one
# machine. Use a fresh DEMOGYM_OUT per sweep.
#
#   DEMOGYM_OUT=/shared/sweep1 DEMOGYM_EXPERIMENT=cartpole-t1-e1 \
#     sbatch --array=0-9 scripts/slurm/sweep.sbatch
#   (scripts/slurm/submit.sh sweep does this and queues the summary)
#
# Parameters (environment): DEMOGYM_OUT, DEMOGYM_BIN as in collect.sbatch;
#   DEMOGYM_EXPERIMENT [cartpole-t1-e1]  DEMOGYM_SEED S [0]
#   DEMOGYM_SEEDS K [the array's task count]
#   DEMOGYM_EXPERIMENT_ARGS  more experiment flags, e.g. "--epochs 200" []
# A requeued task runs its seed again from the start: the same results (its
# timings aside).
#SBATCH --job-name=demogym-sweep
#SBATCH --array=0-4
#SBATCH --cpus-per-task=2
#SBATCH --output=demogym-%x-%A_%a.out
#SBATCH --open-mode=append
#SBATCH --requeue
set -euo pipefail

die() { echo "sweep.sbatch: $*" >&2; exit 1; }
[ -n "${SLURM_ARRAY_TASK_ID:-}" ] || die "submit as an array: sbatch --array=0-(K-1) sweep.sbatch"
bin="${DEMOGYM_BIN:-$(command -v demogym || echo "${SLURM_SUBMIT_DIR:-$PWD}/build/bin/demogym")}"
[ -x "$bin" ] || die "no demogym binary at '$bin': set DEMOGYM_BIN (a path every node sees)"
out="${DEMOGYM_OUT:-${SLURM_SUBMIT_DIR:-$PWD}/demogym-out}"
mkdir -p "$out"

index="$SLURM_ARRAY_TASK_ID"
seeds="${DEMOGYM_SEEDS:-${SLURM_ARRAY_TASK_COUNT:-}}"
if [ -z "$seeds" ] || [ "$index" -ge "$seeds" ]; then
  die "task $index is outside DEMOGYM_SEEDS=$seeds (the array must be 0-(K-1))"
fi

threads=()
if [ -n "${SLURM_CPUS_PER_TASK:-}" ] && "$bin" experiment --help 2>&1 | grep -q -- '--threads'; then
  threads=(--threads "$SLURM_CPUS_PER_TASK")
fi

read -ra extra <<<"${DEMOGYM_EXPERIMENT_ARGS:-}"  # a list of flags
# --force: seed_<s> is this task's own; a requeued task runs it again
set -x
exec "$bin" experiment "${DEMOGYM_EXPERIMENT:-cartpole-t1-e1}" --seed "${DEMOGYM_SEED:-0}" \
  "${extra[@]}" "${threads[@]}" \
  --seeds "$seeds" --seed-index "$index" --force --out "$out"
