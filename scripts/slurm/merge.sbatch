#!/bin/bash
# The step after an array: joins its parts with `demogym merge`. Submit it
# with --dependency=afterok:ARRAY_JOB so that it starts once every task has
# succeeded (scripts/slurm/submit.sh does).
#
#   DEMOGYM_MERGE=dataset (default): $DEMOGYM_OUT/shard-0 .. shard-(N-1) of
#     collect.sbatch -> $DEMOGYM_OUT/dataset, byte-identical
#     (data/main_data.hdf5) to one unsharded collect of the same arguments;
#     metadata.json the same but for a `combined_datasets` list.
#   DEMOGYM_MERGE=experiments: $DEMOGYM_OUT/part-0 .. part-(K-1) of
#     sweep.sbatch -> $DEMOGYM_OUT/sweep (`demogym merge --experiments`: the
#     seeds' runs and the summary over them, as `experiment --seeds K`).
#
# Parameters (environment): DEMOGYM_OUT, DEMOGYM_BIN as in collect.sbatch;
#   DEMOGYM_SHARDS  N, the array's task count (required: it names the parts,
#                   so a missing part fails the merge instead of shrinking it)
#   DEMOGYM_MERGED  where the merge goes [$DEMOGYM_OUT/dataset or $DEMOGYM_OUT/sweep]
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

case "${DEMOGYM_MERGE:-dataset}" in
  dataset) part=shard; merged="${DEMOGYM_MERGED:-$out/dataset}"; kind=() ;;
  experiments) part=part; merged="${DEMOGYM_MERGED:-$out/sweep}"; kind=(--experiments) ;;
  *) die "DEMOGYM_MERGE is dataset or experiments, not '$DEMOGYM_MERGE'" ;;
esac
parts=()
for ((i = 0; i < shards; i++)); do
  [ -d "$out/$part-$i" ] || die "missing $out/$part-$i: did task $i of the array fail?"
  parts+=("$out/$part-$i")
done

set -x
exec "$bin" merge "${kind[@]}" --out "$merged" "${parts[@]}"
