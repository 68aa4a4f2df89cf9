#!/usr/bin/env bash
# Runs the default sweep configs/quick.json end to end: installs what is missing, builds,
# runs (or resumes) the sweep into out/quick.h5, exports the phase-diagram table and draws
# every figure into out/figures/ (vibroshear-plot).
set -euo pipefail
cd "$(dirname "$0")/.."
bash tools/build.sh vibroshear   # the program; tools/test.sh builds the tests
mkdir -p out
./build/vibroshear sweep configs/quick.json --out out/quick.h5
./build/vibroshear export out/quick.h5 --csv out/quick.csv
# The figures with the package vibroshear: its command when installed (docs/python.md),
# else from this checkout with the Python that has numpy, h5py and matplotlib
# (VIBROSHEAR_PYTHON, default Debian's, where tools/setup.sh installs them).
if command -v vibroshear-plot >/dev/null; then
  vibroshear-plot out/quick.h5 --out out/figures
else
  PYTHONPATH="$PWD/tools${PYTHONPATH:+:$PYTHONPATH}" "${VIBROSHEAR_PYTHON:-/usr/bin/python3}" -m vibroshear.plot \
    out/quick.h5 --out out/figures
fi
echo "table: out/quick.csv  figures: out/figures/"
