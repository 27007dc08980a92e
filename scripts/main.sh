#!/usr/bin/env bash
# The main job: install what is missing, build, then with an embedded server
# list the environments and run one short cart-pole rollout.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
bash "$root/scripts/setup.sh"
cd "$root"
mkdir -p out
build/bin/demogym envs
echo
echo "One cart-pole rollout: released from theta = 3.0 rad (near hanging), no force, 2 s:"
build/bin/demogym rollout CartPoleSwingUp-v0 --initial-state 0,0,3.0,0 --constant-action 0 --steps 200
build/bin/demogym rollout CartPoleSwingUp-v0 --initial-state 0,0,3.0,0 --constant-action 0 \
  --steps 200 --json > out/rollout.json
echo "trajectory written to out/rollout.json"
