#!/bin/bash
# The step after an array: joins its parts with `demogym merge`. Submit it
# with --dependency=afterok:ARRAY_JOB so that it starts once every task has
# succeeded (scripts/slurm/submit.sh does).
#
#   DEMOGYM_MERGE=dataset (default): $DEMOGYM_OUT/shard-0 .. shard-(N-1) of
#     collect.sbatch -> $DEMOGYM_OUT/dataset, byte-identical
#     (data/main_data.hdf5) to one unsharded collect of the same arguments;
#     metadata.json the same but for a `combined_datasets` list.
#   DEMOGYM_MERGE=evaluations: $DEMOGYM_OUT/evaluation-0.json .. -(N-1).json
#     of evaluate.sbatch -> $DEMOGYM_OUT/evaluation.json, the whole protocol's
#     result (`demogym merge --evaluations`).
#   DEMOGYM_MERGE=experiments: the $DEMOGYM_OUT/seed_<s>/ runs of sweep.sbatch
#     -> $DEMOGYM_OUT/summary.json, as `experiment --seeds K` writes it
#     (`demogym merge --experiments`, which refuses a missing or extra seed).
#   DEMOGYM_MERGE=benchmark: $DEMOGYM_OUT/part-0 .. part-(N-1) of
#     benchmark.sbatch -> $DEMOGYM_OUT/benchmark, summary.json byte-identical
#     to one unsharded `demogym benchmark run` (`demogym merge --benchmark`).
#
# Parameters (environment): DEMOGYM_OUT, DEMOGYM_BIN as in collect.sbatch;
#   DEMOGYM_SHARDS  N, the array's task count (required: it names the parts,
#                   so a missing part fails the merge instead of shrinking it)
#   DEMOGYM_MERGED  where the merge goes [as above]
# The merge writes under a temporary name and renames, so a requeued merge
# just runs again.
#SBATCH --job-name=demogym-merge
#SBATCH --cpus-per-task=1
#SBATCH --output=demogym-%x-%j.out
#SBATCH --open-mode=append
#SBATCH --requeue
set -euo pipefail

die() { echo "merge.sbatch: $*" >&2; exit 1; }
bin="${DEMOGYM_BIN:-$(command -v demogym || echo "${SLURM_SUBMIT_DIR:-$PWD}/build/bin/demogym")}"
[ -x "$bin" ] || die "no demogym binary at '$bin': set DEMOGYM_BIN (a path every node sees)"
out="${DEMOGYM_OUT:-${SLURM_SUBMIT_DIR:-$PWD}/demogym-out}"
shards="${DEMOGYM_SHARDS:-}"
[[ "$shards" =~ ^[1-9][0-9]*$ ]] || die "set DEMOGYM_SHARDS to the array's task count"

parts=()
case "${DEMOGYM_MERGE:-dataset}" in
  dataset | evaluations)
    if [ "${DEMOGYM_MERGE:-dataset}" = dataset ]; then
      kind=() part=shard- suffix="" merged="${DEMOGYM_MERGED:-$out/dataset}"
    else
      kind=(--evaluations) part=evaluation- suffix=.json
      merged="${DEMOGYM_MERGED:-$out/evaluation.json}"
    fi
    for ((i = 0; i < shards; i++)); do
      [ -e "$out/$part$i$suffix" ] || die "missing $out/$part$i$suffix: did task $i of the array fail?"
      parts+=("$out/$part$i$suffix")
    done
    ;;
  experiments)
    # the seeds' directories; merge checks that they are the K of one sweep
    kind=(--experiments) merged="${DEMOGYM_MERGED:-$out}"
    for d in "$out"/seed_*/; do [ -d "$d" ] && parts+=("${d%/}"); done
    [ ${#parts[@]} -eq "$shards" ] || die "$out holds ${#parts[@]} seed_<s> runs, not the sweep's $shards"
    ;;
  benchmark)
    kind=(--benchmark) merged="${DEMOGYM_MERGED:-$out/benchmark}"
    for ((i = 0; i < shards; i++)); do
      [ -e "$out/part-$i/benchmark.json" ] || die "missing $out/part-$i: did task $i of the array fail?"
      parts+=("$out/part-$i")
    done
    ;;
  *) die "DEMOGYM_MERGE is dataset, evaluations, experiments or benchmark, not '$DEMOGYM_MERGE'" ;;
esac

set -x
# --force: a requeued merge replaces its own result
exec "$bin" merge "${kind[@]}" --force --out "$merged" "${parts[@]}"
