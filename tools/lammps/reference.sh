#!/usr/bin/env bash
# The study's scene in LAMMPS (Debian package lammps, binary lmp), as the outside
# reference for vibroshear's mu and speed. Runs one state point and prints one JSON
# line: LAMMPS's mu and H over the window, and its speed in the dense state.
#
#   [LAW=study|spec] [MUP=mu_p] [DTFRAC=n] tools/lammps/reference.sh [p] [f] [A] [transient] [window] [seed]   (defaults 1 0 1 100 100 1)
#
# DTFRAC: the time step as a fraction of the contact time, dt = t_c / DTFRAC (default 50,
# the study's; vibroshear's scene.dt_fraction is 1 / DTFRAC).
#
# The seed (6th argument, or the environment variable SEED when the argument is absent)
# is the random placement seed of gen_data.py and LAMMPS's `seed` variable; runs with
# different seeds start from independent random placements (tools/lammps/ensemble.sh).
#
# The JSON line: law, friction (mu_p), dtfrac, p, f, A, seed, transient, window, mu, mu_err (batch means of this one
# run: too small, see docs/validation.md), H (mean over the window), samples,
# wall_seconds (the whole run: placement, transient and window), and the speed: the
# time of the window's run ("Loop time" of the last run) per step, per flowing sphere
# and per sphere (counting the 480 wall spheres), on one process.
#
# The window continues the transient's run: the step count and the vibrating plane's phase
# run on (shear_vib.in), so a transient of any length leaves the vibration unbroken.
#
# START=dilated starts the flowing spheres with random velocities, each component normal
# with standard deviation 2 pi f A (V at f = 0), no net momentum, as vibroshear's
# run.start "dilated"; H0=h places them at random between walls h apart (default 26, about
# vibroshear's scene.initial_packing 0.3; 160 is its 0.05, a dilute gas). The JSON line
# records both (start, H0).
#
# SERIES_DIR=dir keeps the window's time series (LAMMPS's series.txt: step, H, mu and the
# vibrating plane's height, each averaged over 50 steps; steps count from the transient's
# start) as dir/lammps_<law>_mup<mu_p>_p<p>_f<f>_A<A>[_dt<DTFRAC>]_seed<seed>.txt
# (_dt<DTFRAC> when DTFRAC is not 50; _dilated and _H0<h> when START or H0 is not the default).
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
p="${1:-1}" f="${2:-0}" A="${3:-1}" tinit="${4:-100}" trun="${5:-100}" seed="${6:-${SEED:-1}}"
[[ "$seed" =~ ^[0-9]+$ && "$seed" -ge 1 ]] || { echo "reference.sh: seed must be a positive integer, got '$seed'" >&2; exit 2; }
# LAW=study (default): the study's gran/hooke input; LAW=spec: pair granular with every
# contact's restitution e_n and, with MUP > 0, frictional spheres (shear_vib.in).
law="${LAW:-study}" mup="${MUP:-0}" dtfrac="${DTFRAC:-50}" start="${START:-dense}" h0="${H0:-26}"
[[ "$start" == dense || "$start" == dilated ]] || { echo "reference.sh: START must be dense or dilated, got '$start'" >&2; exit 2; }
[[ "$h0" =~ ^[0-9]+([.][0-9]+)?$ ]] && awk -v h="$h0" 'BEGIN { exit !(h >= 20) }' || { echo "reference.sh: H0 must be a number of at least 20 (d, the walls' distance at the placement), got '$h0'" >&2; exit 2; }
[[ "$dtfrac" =~ ^[0-9]+$ && "$dtfrac" -ge 10 ]] || { echo "reference.sh: DTFRAC must be an integer of at least 10 (dt = t_c / DTFRAC), got '$dtfrac'" >&2; exit 2; }
[[ "$law" == study || "$law" == spec ]] || { echo "reference.sh: LAW must be study or spec, got '$law'" >&2; exit 2; }
[[ "$law" == spec || "$mup" == 0 ]] || { echo "reference.sh: MUP > 0 needs LAW=spec (gran/hooke is frictionless here)" >&2; exit 2; }
if [[ -n "${SERIES_DIR:-}" ]]; then
  mkdir -p "$SERIES_DIR" || { echo "reference.sh: SERIES_DIR '$SERIES_DIR' cannot be created" >&2; exit 2; }
  SERIES_DIR="$(cd "$SERIES_DIR" && pwd)"
fi
command -v lmp >/dev/null || { echo "lammps is not installed: run tools/setup.sh" >&2; exit 1; }
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
cd "$work"
start_time=$(date +%s.%N)
/usr/bin/python3 "$here/gen_data.py" 3150 "$h0" "$seed" init.data >/dev/null
vstart=0
[[ "$start" == dense ]] || vstart=$(awk -v f="$f" -v A="$A" 'BEGIN { print (f > 0 ? 2 * 3.141592653589793 * f * A : 1.0) }')
OMP_NUM_THREADS=1 lmp -in "$here/shear_vib.in" -var p "$p" -var f "$f" -var A "$A" \
  -var tinit "$tinit" -var trun "$trun" -var seed "$seed" -var law "$law" -var mup "$mup" -var dtfrac "$dtfrac" \
  -var vstart "$vstart" -log log.lammps -screen none
end=$(date +%s.%N)
dtname=""; [[ "$dtfrac" == 50 ]] || dtname="_dt${dtfrac}"
[[ "$start" == dense ]] || dtname="${dtname}_dilated"
[[ "$h0" == 26 ]] || dtname="${dtname}_H0${h0}"
[[ -z "${SERIES_DIR:-}" ]] || cp series.txt "$SERIES_DIR/lammps_${law}_mup${mup}_p${p}_f${f}_A${A}${dtname}_seed${seed}.txt"
/usr/bin/python3 - "$p" "$f" "$A" "$seed" "$tinit" "$trun" "$start_time" "$end" "$law" "$mup" "$dtfrac" "$start" "$h0" <<'PY'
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
a = sys.argv
print(json.dumps({"program": "lammps", "law": a[9], "friction": float(a[10]), "dtfrac": int(a[11]), "p": float(a[1]), "f": float(a[2]), "A": float(a[3]),
                  "seed": int(a[4]), "transient": float(a[5]), "window": float(a[6]), "start": a[12], "H0": float(a[13]),
                  "mu": mu.mean(), "mu_err": err, "H": H.mean(), "samples": len(mu),
                  "wall_seconds": round(float(a[8]) - float(a[7]), 2),
                  "ns_per_particle_step": per_step * 1e9 / 3150, "ns_per_sphere_step": per_step * 1e9 / int(atoms)}))
PY
