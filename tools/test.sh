#!/usr/bin/env bash
# The test command: installs what is missing, builds, runs every test (unit, physics,
# end to end, Python tools) with ctest.
set -euo pipefail
cd "$(dirname "$0")/.."
bash tools/build.sh
ctest --test-dir build --output-on-failure -j"$(nproc)"
