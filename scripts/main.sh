#!/usr/bin/env bash
# The main job: install what is missing, build, then with an embedded server
# list the environments and run seed 001's first experiment end to end
# (cartpole-t1-e1: demonstrations -> behavioural cloning -> grid36 and
# random:100,7), writing its dataset, policy, results and pictures under out/;
# then the benchmark imitation-v1's quick run into out/benchmark-quick/ (its
# summary and page; a rerun keeps the cells it has, --force replaces a run of
# another suite version).
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
bash "$root/scripts/setup.sh"
cd "$root"
mkdir -p out
build/bin/demogym envs
echo
echo "Seed 001 experiment cartpole-t1-e1 (5 demonstrations of bangbang-pd, 1 deg sensor noise,"
echo "0.1 N^2 actuator disturbance; a 2-5-1 MLP trained by Levenberg-Marquardt):"
build/bin/demogym experiment cartpole-t1-e1 --force --out out/cartpole-t1-e1
echo
echo "Pictures (seed 001 figs 5.5-5.10) of the run, from its results.json (no server):"
PYTHONPATH="$root/clients/python" /usr/bin/python3 -m demogym.report out/cartpole-t1-e1
echo "dataset, policy, results and pictures: out/cartpole-t1-e1/ (index.md links them)"
echo
echo "Benchmark imitation-v1, quick (every task and learner at the smallest label budget,"
echo "2 random seeds, short training; a rerun keeps the cells already run):"
build/bin/demogym benchmark run imitation-v1 --quick --force --out out/benchmark-quick
echo "benchmark summary: out/benchmark-quick/summary.md; its page: out/benchmark-quick/index.html"
