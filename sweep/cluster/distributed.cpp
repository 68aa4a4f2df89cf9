// `vibroshear sweep` beyond one workstation (see distributed.hpp and docs/cluster.md):
// a shard's share, an MPI run, or the plain sweep; whether an MPI launcher started this process.
#include "sweep/cluster/distributed.hpp"

#include <algorithm>
#include <cstdlib>
#include <stdexcept>
#include <string>
#include <utility>

#include "sweep/cluster/mpi_farm.hpp"

namespace fs = std::filesystem;

namespace vibroshear {

namespace {

bool env_set(const char* name) {
    const char* v = std::getenv(name);
    return v != nullptr && *v != '\0';
}

// The number of processes the launcher started, from its environment (1 when unknown).
[[maybe_unused]] int launched_size() {
    for (const char* name : {"OMPI_COMM_WORLD_SIZE", "PMI_SIZE", "MV2_COMM_WORLD_SIZE"})
        if (env_set(name)) return std::max(1, std::atoi(std::getenv(name)));
    return 1;
}

}  // namespace

bool mpi_launched() {
    for (const char* name : {"OMPI_COMM_WORLD_SIZE", "PMIX_RANK", "PMI_RANK", "PMI_SIZE", "MV2_COMM_WORLD_SIZE"})
        if (env_set(name)) return true;
    return false;
}

#ifdef VIBROSHEAR_HAVE_MPI
bool built_with_mpi() { return true; }
#else
bool built_with_mpi() { return false; }
#endif

std::optional<SweepReport> run_sweep_distributed(const SweepConfig& config, const fs::path& out, SweepOptions options,
                                                 const Shard& shard) {
    const SweepConfig used = shard.any() ? shard_config(config, shard) : config;
    if (shard.any())
        options.select_jobs = [shard, &config](std::vector<JobSpec> jobs) { return shard_jobs(config, jobs, shard); };
#ifdef VIBROSHEAR_HAVE_MPI
    if (mpi_launched()) return mpi::run_mpi(used, out, std::move(options));
#else
    if (mpi_launched() && launched_size() > 1)
        throw std::runtime_error("this vibroshear was built without MPI (CMake option VIBROSHEAR_MPI, on when "
                                 "libopenmpi-dev is installed): under mpirun each of the " +
                                 std::to_string(launched_size()) +
                                 " ranks would run the whole sweep; rebuild with MPI, or run without mpirun");
#endif
    return run_sweep(used, out, options);
}

}  // namespace vibroshear
