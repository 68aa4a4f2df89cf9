#!/usr/bin/env bash
# Installs every build, test and plotting dependency of vibroshear from Debian's
# packages. Idempotent: packages already present are left alone. Needs root (or sudo).
set -euo pipefail

packages=(
  build-essential cmake pkg-config git          # compiler and build system
  libeigen3-dev                                  # small fixed-size vector algebra in the engine
  libhdf5-dev                                    # results file (C API, wrapped in sweep/io/h5)
  nlohmann-json3-dev                             # config parsing
  libcli11-dev                                   # command line
  doctest-dev                                    # unit and physics tests
  libboost-dev                                   # Boost.Math (header-only): Student's t quantiles of replica intervals
  python3-numpy python3-h5py python3-matplotlib  # the Python package vibroshear (tools/vibroshear/, docs/python.md)
  python3-setuptools python3-pip python3-venv    # pip install --no-build-isolation ./tools into a venv, offline
  python3-jsonschema                             # config and results schema checks in tests
  python3-xarray python3-h5netcdf                # tests open the phase diagram as a labelled grid
  python3-pandas                                 # tests read the CSV tables as pandas does
  python3-ase                                    # tests read the snapshots (extended XYZ) as ASE does
  python3-scipy                                  # vibroshear.snapshot_structure (neighbours, bond order)
  lammps                                         # outside reference (tools/lammps_reference.sh)
  hyperfine                                      # whole-command timing in benchmarks
  openmpi-bin libopenmpi-dev                     # MPI: mpirun and the library of the MPI job farm (docs/cluster.md)
  slurm-wlm                                      # Slurm (slurmctld, slurmd, sbatch): tools/slurm/local_cluster.sh runs the batch scripts for real
  munge                                          # Slurm's authentication daemon, needed by the one-node Slurm of tools/slurm/
)

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if ((${#missing[@]} == 0)); then
  echo "setup: all ${#packages[@]} packages present"
  exit 0
fi
SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
echo "setup: installing ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
