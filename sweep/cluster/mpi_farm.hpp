// Rank 0 of an MPI run (docs/cluster.md; built with VIBROSHEAR_MPI): the ordinary sweep
// (run_sweep) whose jobs go to free slots on every rank, the other ranks running as
// workers (mpi_worker.hpp). One rank alone runs the plain sweep.
#pragma once

#include <filesystem>
#include <optional>

#include "sweep/config/config.hpp"
#include "sweep/run/sweep.hpp"

namespace vibroshear::mpi {

// Starts MPI; on rank 0 runs the sweep over the slots of every rank and returns its report,
// on a worker rank serves rank 0 and returns nullopt. Throws as run_sweep does, and when a
// rank was started with another config or --out than rank 0.
std::optional<SweepReport> run_mpi(const SweepConfig& config, const std::filesystem::path& out, SweepOptions options);

}  // namespace vibroshear::mpi
