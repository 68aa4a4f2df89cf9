#!/usr/bin/env bash
# Installs what is missing (tools/setup.sh), then configures and builds vibroshear in build/.
# With arguments, builds only those CMake targets (`bash tools/build.sh vibroshear`: the
# program alone, without the tests); without, everything.
set -euo pipefail
cd "$(dirname "$0")/.."
bash tools/setup.sh
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release
targets=()
for target in "$@"; do targets+=(--target "$target"); done
cmake --build build -j"$(nproc)" "${targets[@]}"
