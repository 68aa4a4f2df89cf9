#!/usr/bin/env bash
# The study's scene in LAMMPS (Debian package lammps, binary lmp), as the outside
# reference for vibroshear's mu and speed. Runs one state point and prints one JSON
# line: LAMMPS's mu and H over the window, and its speed in the dense state.
#
#   tools/lammps/reference.sh [p] [f] [A] [transient] [window]     (defaults 1 0 1 100 100)
#
# Speed: the time of the window's run ("Loop time" of the last run) per step, per
# flowing sphere and per sphere (counting the 480 wall spheres), on one process.
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
p="${1:-1}" f="${2:-0}" A="${3:-1}" tinit="${4:-100}" trun="${5:-100}"
command -v lmp >/dev/null || { echo "lammps is not installed: run tools/setup.sh" >&2; exit 1; }
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
cd "$work"
/usr/bin/python3 "$here/gen_data.py" 3150 26 1 init.data >/dev/null
OMP_NUM_THREADS=1 lmp -in "$here/shear_vib.in" -var p "$p" -var f "$f" -var A "$A" \
  -var tinit "$tinit" -var trun "$trun" -log log.lammps -screen none
/usr/bin/python3 - "$p" "$f" "$A" <<'PY'
import json, re, sys
import numpy as np
d = np.loadtxt("series.txt")
loop = [l for l in open("log.lammps") if l.startswith("Loop time")][-1]
seconds, steps, atoms = re.match(r"Loop time of ([\d.eE+-]+) on \d+ procs for (\d+) steps with (\d+) atoms", loop).groups()
per_step = float(seconds) / int(steps)
mu, H = d[:, 2], d[:, 1]
# error of the mean from batch means (10 batches), the samples being autocorrelated
b = np.array_split(mu, 10)
err = np.std([x.mean() for x in b], ddof=1) / np.sqrt(10)
print(json.dumps({"program": "lammps", "p": float(sys.argv[1]), "f": float(sys.argv[2]), "A": float(sys.argv[3]),
                  "mu": mu.mean(), "mu_err": err, "H": H.mean(), "samples": len(mu),
                  "ns_per_particle_step": per_step * 1e9 / 3150, "ns_per_sphere_step": per_step * 1e9 / int(atoms)}))
PY
