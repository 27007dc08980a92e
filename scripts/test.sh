#!/usr/bin/env bash
# The test command: install what is missing, build, run the whole suite.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
bash "$root/scripts/setup.sh"
cd "$root"
ctest --test-dir build --output-on-failure -j2 --timeout 600
