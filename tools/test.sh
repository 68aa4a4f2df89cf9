#!/usr/bin/env bash
# The test command: installs what is missing, builds, runs every test (unit, physics,
# end to end, Python tools) with ctest. Then the engine's physics tests once more for
# each fallback force kernel (AVX2 without AVX-512, and plain x86-64), which a build
# for this machine's processor does not run.
set -euo pipefail
cd "$(dirname "$0")/.."
bash tools/build.sh
ctest --test-dir build --output-on-failure -j"$(nproc)"
for arch in x86-64-v3 x86-64; do
  echo "== engine tests built for -march=$arch"
  cmake -S . -B "build-$arch" -DCMAKE_BUILD_TYPE=Release -DVIBROSHEAR_ARCH="$arch" >/dev/null
  cmake --build "build-$arch" -j"$(nproc)" --target test_engine
  "build-$arch/tests/test_engine"
done
