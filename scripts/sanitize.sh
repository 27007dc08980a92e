#!/usr/bin/env bash
# The checks beyond the test suite (run by .ci/run after scripts/test.sh):
#  1. build-asan/: everything with -DDEMOGYM_SANITIZE=ON (ASan + UBSan, halt
#     on the first error) at -O1 with line tables only (-g1: file:line in
#     every report; half the compile time of -O2 -g, docs/decisions.md
#     "CI time") and the whole test suite run there;
#  2. build-fuzz/: the libFuzzer target over request decoding and dispatch
#     (clang, -DDEMOGYM_FUZZ=ON), run for DEMOGYM_FUZZ_SECONDS (120) seconds.
# Each build dir is separate from build/. Fails on the first failure.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
jobs="$(nproc 2>/dev/null || echo 2)"
export ASAN_OPTIONS="${ASAN_OPTIONS:-halt_on_error=1:detect_leaks=1:abort_on_error=1}"
export UBSAN_OPTIONS="${UBSAN_OPTIONS:-halt_on_error=1:print_stacktrace=1}"

echo "sanitize: ASan + UBSan build in build-asan/" >&2
cmake -S "$root" -B "$root/build-asan" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DDEMOGYM_SANITIZE=ON \
  -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -g1 -DNDEBUG" -DCMAKE_C_FLAGS_RELWITHDEBINFO="-O1 -g1 -DNDEBUG" >&2
cmake --build "$root/build-asan" -j"$jobs" >&2
ctest --test-dir "$root/build-asan" --output-on-failure -j2 --timeout 1200

echo "sanitize: libFuzzer target in build-fuzz/" >&2
CC=clang CXX=clang++ cmake -S "$root" -B "$root/build-fuzz" -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DDEMOGYM_FUZZ=ON -DDEMOGYM_BUILD_TESTS=OFF \
  -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O2 -g1 -DNDEBUG" -DCMAKE_C_FLAGS_RELWITHDEBINFO="-O2 -g1 -DNDEBUG" \
  -DDEMOGYM_FUZZ_SECONDS="${DEMOGYM_FUZZ_SECONDS:-120}" >&2
cmake --build "$root/build-fuzz" -j"$jobs" --target fuzz_dispatch >&2
ctest --test-dir "$root/build-fuzz" -R fuzz_dispatch --output-on-failure
