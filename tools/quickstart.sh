#!/usr/bin/env bash
# Runs the default sweep configs/quick.json end to end: installs what is missing, builds,
# runs (or resumes) the sweep into out/quick.h5, exports the phase-diagram table and draws
# every figure into out/figures/.
set -euo pipefail
cd "$(dirname "$0")/.."
bash tools/build.sh
mkdir -p out
./build/vibroshear sweep configs/quick.json --out out/quick.h5
./build/vibroshear export out/quick.h5 --csv out/quick.csv
/usr/bin/python3 tools/plot_results.py out/quick.h5 --out out/figures
echo "table: out/quick.csv  figures: out/figures/"
