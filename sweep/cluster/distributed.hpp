// Beyond one workstation (docs/cluster.md):
//
// - Shards: `vibroshear sweep CONFIG --out SHARD.h5 --shard I/N` runs the I-th of N
//   cost-balanced shares of the jobs (sweep/plan/shards.hpp) into its own results file
//   and journal; `vibroshear merge` (sweep/cluster/merge.hpp) joins the shards' job
//   records into the one results file.
// - MPI (built with VIBROSHEAR_MPI): under mpirun with more than one rank, rank 0 owns
//   the journal and the results file and runs the ordinary sweep (sweep/run/sweep.cpp) whose
//   jobs, references then longest first, go to free slots on every rank (rank 0's own threads included):
//   one job per thread, --threads threads per rank. A worker rank runs the job with
//   run_job and sends its outcome back as the bytes of its job record; rank 0 records it.
//   Workers write their jobs' checkpoints straight into the journal folder (a file
//   system shared by all ranks is assumed), so a killed MPI job resumes from them. A
//   rank that stops answering (no heartbeat for VIBROSHEAR_MPI_TIMEOUT seconds, default
//   60) is dropped: its running jobs go to other slots and continue from their last
//   checkpoints. Same results file, bit for bit apart from wall times, as the plain sweep.
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "sweep/config/config.hpp"
#include "sweep/plan/shards.hpp"
#include "sweep/run/sweep.hpp"

namespace vibroshear {

// True when the environment says an MPI launcher (mpirun, srun --mpi) started this process.
bool mpi_launched();
// True when built with MPI (CMake option VIBROSHEAR_MPI).
bool built_with_mpi();

// The sweep as `vibroshear sweep` asks for it: a shard's, an MPI run's (under mpirun with
// more than one rank), or the plain sweep (run_sweep). Returns the report on the process
// that owns the results file; nullopt on MPI worker ranks (rank 0 reports for all).
// Throws as run_sweep does; refuses to run under mpirun with several ranks when built
// without MPI (each rank would run the whole sweep).
std::optional<SweepReport> run_sweep_distributed(const SweepConfig& config, const std::filesystem::path& out,
                                                 SweepOptions options, const Shard& shard);

}  // namespace vibroshear
