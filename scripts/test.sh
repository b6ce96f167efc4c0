#!/usr/bin/env bash
# Second set-up command: installs every dependency, builds, and runs the whole test suite.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
bash "$root/scripts/setup.sh"
bash "$root/scripts/build.sh"
# The libFuzzer targets of every input parser (fuzz/README.md), in a build of their own with clang.
if command -v clang++-14 >/dev/null 2>&1; then
  CC=clang-14 CXX=clang++-14 cmake -S "$root" -B "$root/build-fuzz" -DCMAKE_BUILD_TYPE=Release \
    -DMOLMESH_FUZZERS=ON -DMOLMESH_BUILD_BENCHMARKS=OFF -DMOLMESH_FUZZ_SEED_MOLMESH="$root/build/app/molmesh"
  cmake --build "$root/build-fuzz" --target molmesh_fuzzers --parallel "${MOLMESH_BUILD_JOBS:-$(nproc)}"
fi
cd "$root/build"
ctest --output-on-failure --parallel "$(nproc)" --timeout 900
# Each parser's fuzzer for a bounded time (20 s): any crash, sanitizer report or stray exception fails.
if [ -d "$root/build-fuzz" ]; then
  cd "$root/build-fuzz"
  ctest -L fuzz --output-on-failure --parallel "$(nproc)"
fi
