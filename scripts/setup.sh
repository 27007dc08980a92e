#!/usr/bin/env bash
# Installs the Debian packages demogym needs (only those missing), then
# configures and builds into build/ (binaries in build/bin/).
# Sourced by scripts/main.sh and scripts/test.sh; safe to run again.
set -euo pipefail

root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
packages=(
  cmake g++ make pkg-config
  libbullet-dev libeigen3-dev
  libzmq3-dev cppzmq-dev
  libprotobuf-dev protobuf-compiler
  libgtest-dev libgmock-dev libbenchmark-dev
  nlohmann-json3-dev libhdf5-dev
  python3-pytest python3-numpy python3-h5py python3-sklearn
  python3-zmq python3-protobuf python3-matplotlib
  python3-pip python3-setuptools python3-venv python3-pil
  clang libclang-rt-dev
  chromium
)

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  echo "setup: installing ${missing[*]}" >&2
  sudo_cmd=()
  [ "$(id -u)" -eq 0 ] || sudo_cmd=(sudo)
  "${sudo_cmd[@]}" apt-get update -qq
  DEBIAN_FRONTEND=noninteractive "${sudo_cmd[@]}" apt-get install -y -qq "${missing[@]}" >&2
fi

jobs="$(nproc 2>/dev/null || echo 2)"
cmake -S "$root" -B "$root/build" -DCMAKE_BUILD_TYPE=Release >&2
cmake --build "$root/build" -j"$jobs" >&2
