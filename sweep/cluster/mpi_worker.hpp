// A worker rank of an MPI run (docs/cluster.md; built with VIBROSHEAR_MPI): `threads`
// threads each running one job at a time as rank 0 sends them, the main thread doing the
// MPI (replies, progress, heartbeats).
#pragma once

#include <filesystem>

#include "sweep/config/config.hpp"

namespace vibroshear::mpi {

// Serves rank 0 until it says quit. Returns true when rank 0 said a rank was lost (then
// MPI_Finalize must be skipped).
bool run_worker(const SweepConfig& config, const std::filesystem::path& out, int threads);

}  // namespace vibroshear::mpi
