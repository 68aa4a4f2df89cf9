#!/bin/bash
# One MPI sweep over several nodes: rank 0 owns the journal and the results file and farms
# the jobs, longest first, to every rank's threads (one job per thread). See docs/cluster.md.
#
#   sbatch tools/slurm/sweep_mpi.sbatch CONFIG.json OUT.h5
#
# Resubmitting the same command after a kill, a timeout or a node failure resumes: finished
# jobs are kept, running ones continue from their last checkpoints (OUT.h5.journal/ must be
# on a file system every node sees). Size it with the #SBATCH lines below or on the sbatch
# command line (it wins): one task per node, --cpus-per-task = the node's cores.
#
# Environment: VIBROSHEAR (the executable, default build/vibroshear, built with MPI); LAUNCH
# (mpirun, the default, or srun: `srun --mpi=pmix`, SRUN_MPI to change the plugin); MPIRUN
# (default mpirun) and MPIRUN_ARGS (extra mpirun options, e.g. --allow-run-as-root).
#SBATCH --job-name=vibroshear-mpi
#SBATCH --nodes=4
#SBATCH --ntasks-per-node=1
#SBATCH --cpus-per-task=32
#SBATCH --time=24:00:00
#SBATCH --output=%x-%j.out
# Slurm's TERM at the time limit reaches every rank: running jobs stop at their next checkpoint.
#SBATCH --signal=TERM@300
set -euo pipefail
config=${1:?usage: sbatch sweep_mpi.sbatch CONFIG.json OUT.h5}
out=${2:?usage: sbatch sweep_mpi.sbatch CONFIG.json OUT.h5}
vibroshear=${VIBROSHEAR:-build/vibroshear}
threads=${SLURM_CPUS_PER_TASK:-1}
ranks=${SLURM_NTASKS:-1}
export OMP_NUM_THREADS=$threads
echo "vibroshear MPI sweep: $ranks ranks x $threads threads on ${SLURM_JOB_NODELIST:-this node}: $config -> $out"
if [ "${LAUNCH:-mpirun}" = srun ]; then
  # Slurm starts the ranks itself (PMIx), one per task, each on its task's cores.
  srun --mpi="${SRUN_MPI:-pmix}" "$vibroshear" sweep "$config" --out "$out" --threads "$threads" --progress never
else
  # OpenMPI's mpirun reads the allocation from Slurm; --bind-to none leaves each rank's
  # threads on its task's cores (Slurm already confines the task to them).
  # shellcheck disable=SC2086
  ${MPIRUN:-mpirun} ${MPIRUN_ARGS:-} -np "$ranks" --map-by "ppr:${SLURM_NTASKS_PER_NODE:-1}:node" --bind-to none \
    "$vibroshear" sweep "$config" --out "$out" --threads "$threads" --progress never
fi
