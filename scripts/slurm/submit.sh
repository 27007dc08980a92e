#!/usr/bin/env bash
# Submits a demogym job array and the step that joins it, queued afterok, and
# prints the job ids ("NAME JOBID" a line):
#
#   scripts/slurm/submit.sh collect [SBATCH_FLAGS...]   # collect.sbatch over
#       DEMOGYM_SHARDS shards [4], then merge.sbatch -> $DEMOGYM_OUT/dataset
#   scripts/slurm/submit.sh evaluate [SBATCH_FLAGS...]  # evaluate.sbatch over
#       DEMOGYM_SHARDS shards [4], then merge.sbatch -> $DEMOGYM_OUT/evaluation.json
#   scripts/slurm/submit.sh sweep [SBATCH_FLAGS...]     # sweep.sbatch over
#       DEMOGYM_SEEDS seeds [5], then merge.sbatch -> $DEMOGYM_OUT/summary.json
#   scripts/slurm/submit.sh benchmark [SBATCH_FLAGS...] # benchmark.sbatch over
#       DEMOGYM_SHARDS shards [4], then merge.sbatch -> $DEMOGYM_OUT/benchmark
#
# SBATCH_FLAGS go to every job (e.g. --partition=cpu --time=02:00:00
# --cpus-per-task=4); sbatch's own SBATCH_* variables work too. The job
# scripts' parameters (DEMOGYM_ENV, DEMOGYM_TEACHER, DEMOGYM_EPISODES, ...,
# see their headers) are taken from the environment. DEMOGYM_OUT
# [$PWD/demogym-out] must be on a filesystem every node sees; logs go to
# $DEMOGYM_OUT/logs/. DEMOGYM_BIN defaults to this checkout's build/bin/demogym.
# The joining step is cancelled (--kill-on-invalid-dep) when a task fails.
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
usage() { sed -n '2,20p' "${BASH_SOURCE[0]}" | sed 's/^# \{0,1\}//' >&2; exit 2; }
[ $# -ge 1 ] || usage
what="$1"
shift

DEMOGYM_OUT="$(realpath -m "${DEMOGYM_OUT:-$PWD/demogym-out}")"
export DEMOGYM_OUT
if [ -z "${DEMOGYM_BIN:-}" ] && [ -x "$here/../../build/bin/demogym" ]; then
  DEMOGYM_BIN="$(realpath "$here/../../build/bin/demogym")"
  export DEMOGYM_BIN
fi
mkdir -p "$DEMOGYM_OUT/logs"
logs="$DEMOGYM_OUT/logs"

case "$what" in
  collect) array_script=collect.sbatch; count="${DEMOGYM_SHARDS:-4}"; merge=dataset ;;
  evaluate) array_script=evaluate.sbatch; count="${DEMOGYM_SHARDS:-4}"; merge=evaluations ;;
  sweep) array_script=sweep.sbatch; count="${DEMOGYM_SEEDS:-5}"; merge=experiments ;;
  benchmark) array_script=benchmark.sbatch; count="${DEMOGYM_SHARDS:-4}"; merge=benchmark ;;
  *) usage ;;
esac
[[ "$count" =~ ^[1-9][0-9]*$ ]] || { echo "submit.sh: the task count must be >= 1, got '$count'" >&2; exit 2; }
export DEMOGYM_SHARDS="$count" DEMOGYM_MERGE="$merge"   # merge.sbatch names the parts by it
[ "$what" != sweep ] || export DEMOGYM_SEEDS="$count"

# the array, then its join once every task has succeeded (the caller's flags
# first: a --dependency of theirs holds the array, the join's is ours)
array_id="$(sbatch --parsable --export=ALL "$@" --array="0-$((count - 1))" \
  --output="$logs/%x-%A_%a.out" "$here/$array_script")"
array_id="${array_id%%;*}"
join_id="$(sbatch --parsable --export=ALL "$@" --dependency="afterok:$array_id" \
  --kill-on-invalid-dep=yes --output="$logs/%x-%j.out" "$here/merge.sbatch")"
join_id="${join_id%%;*}"
echo "$what $array_id"
echo "merge $join_id"
