#!/usr/bin/env bash
# The Slurm job scripts on a real single-node Slurm (scripts/slurm/local_cluster.sh):
#  1. scripts/slurm/submit.sh collect: a 4-task collect.sbatch array (8
#     cart-pole episodes of 2 s with sensor noise and actuator disturbance),
#     and merge.sbatch queued afterok;
#  2. the merged dataset against one unsharded `demogym collect` of the same
#     arguments: data/main_data.hdf5 byte for byte (cmp), metadata.json equal
#     but for merge's `combined_datasets`;
#  3. `scontrol requeue` of one finished task: it runs again and its shard
#     has the same bytes;
#  4. submit.sh evaluate (submitted with 1.): a 4-task evaluate.sbatch array
#     over random:8,7 and `merge --evaluations`, equal to one unsharded
#     `demogym evaluate --json`;
#  5. submit.sh benchmark (submitted with 1.): a 2-task benchmark.sbatch
#     array over a two-cell suite file (bc, one budget, 2 seeds) and
#     `merge --benchmark`: summary.json byte for byte the unsharded run's.
# Stops everything it started (trap on EXIT: jobs, slurmd, slurmctld, munged
# by PID). Needs build/bin/demogym (scripts/test.sh builds it; or
# DEMOGYM_BIN). Exit 0 pass, 1 fail, 77 skip (not root, no apt-get: the
# cluster cannot run here).
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
slurm="$root/scripts/slurm"
bin="${DEMOGYM_BIN:-$root/build/bin/demogym}"
start_s=$SECONDS

say() { echo "slurm smoke: $*" >&2; }
[ -x "$bin" ] || { say "FAIL: no $bin (build first: bash scripts/test.sh)"; exit 1; }
[ "$(id -u)" -eq 0 ] || { say "SKIP: needs root for a local Slurm (uid $(id -u))"; exit 77; }

work="$(mktemp -d /tmp/demogym-slurm-smoke.XXXXXX)"
cluster=""
finish() {
  local rc=$?
  if [ "$rc" -ne 0 ] && [ "$rc" -ne 77 ]; then
    for f in "$work"/out/logs/* "$cluster"/log/slurmctld.log "$cluster"/log/slurmd.log; do
      [ -f "$f" ] && { echo "--- $f" >&2; tail -n 30 "$f" >&2; }
    done
  fi
  [ -n "$cluster" ] && "$slurm/local_cluster.sh" stop "$cluster"
  rm -rf "$work"
  [ -n "$cluster" ] && rm -rf "$cluster"
  exit "$rc"
}
trap finish EXIT

rc=0
cluster="$("$slurm/local_cluster.sh" start)" || rc=$?
[ "$rc" -eq 0 ] || exit "$rc"  # 77: skip (the reason is on stderr)
say "cluster up after $((SECONDS - start_s)) s"
export SLURM_CONF="$cluster/slurm.conf"

# wait_jobs SECONDS ID...: polls squeue (sbatch --wait polls slowly), then
# checks that every job (every array task) COMPLETED.
wait_jobs() {
  local seconds="$1" ids i
  shift
  ids="$(IFS=,; echo "$*")"
  for ((i = 0; i < seconds * 5; i++)); do
    [ -z "$(squeue -h -j "$ids" -o %i 2>/dev/null)" ] && break
    sleep 0.2
  done
  [ -z "$(squeue -h -j "$ids" -o %i 2>/dev/null)" ] || { say "FAIL: jobs $ids still queued after $seconds s"; exit 1; }
  local states
  states="$(for id in "$@"; do scontrol -o show job "$id"; done | grep -o 'JobState=[A-Z_]*' | sort | uniq -c)"
  if grep -v -q 'JobState=COMPLETED' <<<"$states"; then
    say "FAIL: jobs $ids ended as: $states"
    exit 1
  fi
}

# 1. the array and its merge
export DEMOGYM_OUT="$work/out" DEMOGYM_BIN="$bin" DEMOGYM_SHARDS=4 \
  DEMOGYM_ENV=CartPoleSwingUp-v0 DEMOGYM_TEACHER=bangbang-pd DEMOGYM_EPISODES=8 \
  DEMOGYM_DURATION=2 DEMOGYM_SEED=7 DEMOGYM_INIT=random \
  DEMOGYM_COLLECT_ARGS="--sensor-noise-deg 1 --actuator-noise-power 0.1"
ids="$("$slurm/submit.sh" collect --cpus-per-task=1)"
collect_id="$(awk '$1 == "collect" {print $2}' <<<"$ids")"
merge_id="$(awk '$1 == "merge" {print $2}' <<<"$ids")"
export DEMOGYM_PROTOCOL=random:8,7 DEMOGYM_EVALUATE_ARGS="--duration 5 --sensor-noise-deg 1"
ids="$("$slurm/submit.sh" evaluate --cpus-per-task=1)"
evaluate_id="$(awk '$1 == "evaluate" {print $2}' <<<"$ids")"
evaluate_merge_id="$(awk '$1 == "merge" {print $2}' <<<"$ids")"
# a two-cell benchmark (one task, bc, one budget of 150 labels, 2 seeds; 3 epochs)
cat >"$work/tiny-suite.json" <<'JSON'
{"format": "demogym-benchmark-suite", "name": "slurm-smoke", "version": "0.1",
 "seeds": 2, "bootstrap": {"reps": 100, "profile_reps": 20, "seed": 1},
 "learners": [{"name": "bc", "kind": "bc"}],
 "tasks": [{"name": "cartpole-swingup", "env_id": "CartPoleSwingUp-v0", "teacher": "bangbang-pd",
   "env_options": {"sensor_noise_deg": 1.0, "actuator_noise_power": 0.1},
   "init": "fixed", "episode_duration_s": 2,
   "train": {"inputs": ["theta", "theta_dot"], "hidden": [3], "epochs": 3, "restarts": 1},
   "budgets": [150], "protocols": ["grid36"]}]}
JSON
ids="$(DEMOGYM_SHARDS=2 DEMOGYM_SUITE_FILE="$work/tiny-suite.json" \
  "$slurm/submit.sh" benchmark --cpus-per-task=1)"
benchmark_id="$(awk '$1 == "benchmark" {print $2}' <<<"$ids")"
benchmark_merge_id="$(awk '$1 == "merge" {print $2}' <<<"$ids")"
say "submitted collect array $collect_id, merge $merge_id; evaluate $evaluate_id, merge $evaluate_merge_id; benchmark $benchmark_id, merge $benchmark_merge_id"

# the references, unsharded, while the jobs run
read -ra extra <<<"$DEMOGYM_COLLECT_ARGS"
"$bin" collect "$DEMOGYM_ENV" --teacher "$DEMOGYM_TEACHER" --episodes "$DEMOGYM_EPISODES" \
  --seed "$DEMOGYM_SEED" --duration "$DEMOGYM_DURATION" --init "$DEMOGYM_INIT" \
  "${extra[@]}" --out "$work/reference" >/dev/null
read -ra extra <<<"$DEMOGYM_EVALUATE_ARGS"
"$bin" evaluate "$DEMOGYM_ENV" --teacher "$DEMOGYM_TEACHER" --protocol "$DEMOGYM_PROTOCOL" \
  "${extra[@]}" --json >"$work/evaluation.json"
"$bin" benchmark run --suite-file "$work/tiny-suite.json" --json --out "$work/benchmark" >/dev/null
wait_jobs 90 "$collect_id" "$merge_id" "$evaluate_id" "$evaluate_merge_id" \
  "$benchmark_id" "$benchmark_merge_id"
say "collect, evaluate, benchmark and their merges done after $((SECONDS - start_s)) s"

# 2. byte-identity with the unsharded collect
merged="$DEMOGYM_OUT/dataset"
cmp "$work/reference/data/main_data.hdf5" "$merged/data/main_data.hdf5" ||
  { say "FAIL: merged main_data.hdf5 differs from the unsharded collect's"; exit 1; }
/usr/bin/python3 - "$work/reference" "$merged" "$DEMOGYM_OUT"/shard-{0,1,2,3} <<'PY' ||
import json, sys
reference, merged, *shards = (json.load(open(d + "/data/metadata.json")) for d in sys.argv[1:])
if [s["total_episodes"] for s in shards] != [2, 2, 2, 2]:
    sys.exit(f"shards hold {[s['total_episodes'] for s in shards]} episodes, not 2 each")
merged.pop("combined_datasets", None)
sys.exit(0 if merged == reference else f"metadata differ: {reference} vs {merged}")
PY
  { say "FAIL: merged metadata.json differs from the unsharded collect's"; exit 1; }
say "merged dataset = unsharded collect (main_data.hdf5 byte for byte, metadata)"

# 3. a finished task requeued runs again to the same bytes
shard="$DEMOGYM_OUT/shard-2/data/main_data.hdf5"
cp "$shard" "$work/shard-2.before"
scontrol requeue "${collect_id}_2"
wait_jobs 60 "${collect_id}_2"
restarts="$(scontrol -o show job "${collect_id}_2" | grep -o 'Restarts=[0-9]*')"
[ "$restarts" = Restarts=1 ] || { say "FAIL: task 2 was not requeued ($restarts)"; exit 1; }
cmp "$work/shard-2.before" "$shard" || { say "FAIL: requeued task 2 wrote other bytes"; exit 1; }
say "requeued task 2 ran again to the same bytes"

# 4. the evaluation's parts sum to the unsharded evaluation
/usr/bin/python3 - "$work/evaluation.json" "$DEMOGYM_OUT/evaluation.json" <<'PY' ||
import json, sys
reference, merged = (json.load(open(p)) for p in sys.argv[1:])
sys.exit(0 if merged == reference else f"evaluations differ: {reference} vs {merged}")
PY
  { say "FAIL: merged evaluation.json differs from the unsharded evaluate --json"; exit 1; }
say "merged evaluation = unsharded evaluate --json"

# 5. the benchmark's merged parts: the unsharded run's summary.json bytes
for i in 0 1; do
  [ ! -e "$DEMOGYM_OUT/part-$i/summary.json" ] || { say "FAIL: part-$i is a shard but has a summary"; exit 1; }
done
[ "$(find "$DEMOGYM_OUT/part-0/runs" "$DEMOGYM_OUT/part-1/runs" -name run.json | wc -l)" -eq 2 ] ||
  { say "FAIL: the benchmark parts do not hold the two cells"; exit 1; }
cmp "$work/benchmark/summary.json" "$DEMOGYM_OUT/benchmark/summary.json" ||
  { say "FAIL: merged benchmark summary.json differs from the unsharded run's"; exit 1; }
say "merged benchmark summary.json = unsharded run's, byte for byte"

say "PASS in $((SECONDS - start_s)) s"
