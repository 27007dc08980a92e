#!/bin/bash
# demogym benchmark as a Slurm job array: task I of N runs shard I/N of a
# benchmark suite's work items (the reference rows, then the cells in order
# task, learner, budget, seed; item j goes to shard j mod N) with its own
# embedded server into $DEMOGYM_OUT/part-I. merge.sbatch with
# DEMOGYM_MERGE=benchmark, queued afterok, joins the parts into
# $DEMOGYM_OUT/benchmark: summary.json byte-identical to one unsharded run.
#
#   DEMOGYM_OUT=/shared/bench1 sbatch --array=0-7 scripts/slurm/benchmark.sbatch
#   (scripts/slurm/submit.sh benchmark does this and queues the merge)
#
# Parameters (environment): DEMOGYM_OUT, DEMOGYM_BIN as in collect.sbatch;
#   DEMOGYM_SUITE [imitation-v1], or DEMOGYM_SUITE_FILE a suite file every node sees
#   DEMOGYM_BENCHMARK_ARGS  more run flags, e.g. "--quick" or "--learners bc --seeds 2" []
#   DEMOGYM_SHARDS N [the array's task count]; the same N for every task
# Requeue: a requeued task keeps the cells its part already holds (each
# run.json is written atomically when its cell ends) and runs the rest.
# --force: the part is this task's own; one left there by another suite or
# selection is replaced.
#SBATCH --job-name=demogym-benchmark
#SBATCH --array=0-3
#SBATCH --cpus-per-task=2
#SBATCH --output=demogym-%x-%A_%a.out
#SBATCH --open-mode=append
#SBATCH --requeue
set -euo pipefail

die() { echo "benchmark.sbatch: $*" >&2; exit 1; }
[ -n "${SLURM_ARRAY_TASK_ID:-}" ] || die "submit as an array: sbatch --array=0-(N-1) benchmark.sbatch"
bin="${DEMOGYM_BIN:-$(command -v demogym || echo "${SLURM_SUBMIT_DIR:-$PWD}/build/bin/demogym")}"
[ -x "$bin" ] || die "no demogym binary at '$bin': set DEMOGYM_BIN (a path every node sees)"
out="${DEMOGYM_OUT:-${SLURM_SUBMIT_DIR:-$PWD}/demogym-out}"
mkdir -p "$out"

index="$SLURM_ARRAY_TASK_ID"
shards="${DEMOGYM_SHARDS:-${SLURM_ARRAY_TASK_COUNT:-}}"
if [ -z "$shards" ] || [ "$index" -ge "$shards" ]; then
  die "task $index is outside DEMOGYM_SHARDS=$shards (the array must be 0-(N-1))"
fi

if [ -n "${DEMOGYM_SUITE_FILE:-}" ]; then
  [ -f "$DEMOGYM_SUITE_FILE" ] || die "no suite file '$DEMOGYM_SUITE_FILE' (a path every node sees)"
  suite=(--suite-file "$DEMOGYM_SUITE_FILE")
else
  suite=("${DEMOGYM_SUITE:-imitation-v1}")
fi
read -ra extra <<<"${DEMOGYM_BENCHMARK_ARGS:-}"  # a list of flags
set -x
exec "$bin" benchmark run "${suite[@]}" "${extra[@]}" \
  --shard "$index/$shards" --force --out "$out/part-$index"
