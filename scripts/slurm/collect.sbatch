#!/bin/bash
# demogym collect as a Slurm job array: task I of N collects shard I/N of the
# episodes with its own embedded server (no --endpoint) into
# $DEMOGYM_OUT/shard-I. `demogym merge` (merge.sbatch) then joins the shards
# into a dataset byte-identical to one unsharded collect.
#
#   DEMOGYM_OUT=/shared/run1 sbatch --array=0-7 scripts/slurm/collect.sbatch
#   (scripts/slurm/submit.sh collect does this and queues the merge after it)
#
# Parameters (environment, sbatch passes it on; defaults in brackets):
#   DEMOGYM_OUT       dataset folder on a shared filesystem [$SLURM_SUBMIT_DIR/demogym-out]
#   DEMOGYM_BIN       the demogym binary, on a shared filesystem
#                     [demogym on PATH, else $SLURM_SUBMIT_DIR/build/bin/demogym]
#   DEMOGYM_ENV [CartPoleSwingUp-v0]  DEMOGYM_TEACHER [bangbang-pd]
#   DEMOGYM_EPISODES [100]  DEMOGYM_SEED [0]  DEMOGYM_DURATION [50]  DEMOGYM_INIT [fixed]
#   DEMOGYM_COLLECT_ARGS  more collect flags, e.g. "--sensor-noise-deg 1" []
#   DEMOGYM_SHARDS    N [the array's task count]; the same N for every task
#
# Requeue: a task requeued (node failure, preemption) runs again with the
# same arguments; collect resumes from its journal ($DEMOGYM_OUT/shard-I.journal)
# and writes the shard under a temporary name, renamed into place at the end,
# so a rerun ends with the same bytes and a reader never sees half a shard.
#SBATCH --job-name=demogym-collect
#SBATCH --array=0-3
#SBATCH --cpus-per-task=2
#SBATCH --output=demogym-%x-%A_%a.out
#SBATCH --open-mode=append
#SBATCH --requeue
set -euo pipefail

die() { echo "collect.sbatch: $*" >&2; exit 1; }
[ -n "${SLURM_ARRAY_TASK_ID:-}" ] || die "submit as an array: sbatch --array=0-(N-1) collect.sbatch"
bin="${DEMOGYM_BIN:-$(command -v demogym || echo "${SLURM_SUBMIT_DIR:-$PWD}/build/bin/demogym")}"
[ -x "$bin" ] || die "no demogym binary at '$bin': set DEMOGYM_BIN (a path every node sees)"
out="${DEMOGYM_OUT:-${SLURM_SUBMIT_DIR:-$PWD}/demogym-out}"
mkdir -p "$out"

index="$SLURM_ARRAY_TASK_ID"
shards="${DEMOGYM_SHARDS:-${SLURM_ARRAY_TASK_COUNT:-}}"
if [ -z "$shards" ] || [ "$index" -ge "$shards" ]; then
  die "task $index is outside DEMOGYM_SHARDS=$shards (the array must be 0-(N-1))"
fi

# the embedded server sized to the allocation, when this demogym can be told
threads=()
if [ -n "${SLURM_CPUS_PER_TASK:-}" ] && "$bin" collect --help 2>&1 | grep -q -- '--threads'; then
  threads=(--threads "$SLURM_CPUS_PER_TASK")
fi

read -ra extra <<<"${DEMOGYM_COLLECT_ARGS:-}"  # a list of flags
# --force: the shard is this task's own; a requeued task writes it again
set -x
exec "$bin" collect "${DEMOGYM_ENV:-CartPoleSwingUp-v0}" \
  --teacher "${DEMOGYM_TEACHER:-bangbang-pd}" --episodes "${DEMOGYM_EPISODES:-100}" \
  --seed "${DEMOGYM_SEED:-0}" --duration "${DEMOGYM_DURATION:-50}" --init "${DEMOGYM_INIT:-fixed}" \
  "${extra[@]}" "${threads[@]}" \
  --shard "$index/$shards" --force --out "$out/shard-$index"
