// The results file (layout in results_schema/README.md): one HDF5 file per sweep,
// rebuilt whole from the config and the job outcomes.
#pragma once

#include <filesystem>
#include <vector>

#include "sweep/config/config.hpp"
#include "sweep/config/job.hpp"
#include "sweep/io/provenance.hpp"
#include "sweep/stats/summary.hpp"

namespace vibroshear {

namespace h5 {
class File;
}

// Version of the layout written (root attribute layout_version).
inline constexpr int results_layout_version = 1;

// Writes the whole results file at `path` (overwriting it), with the root attributes of
// `provenance` (empty by default: a file written outside a run). Callers that must never
// leave a half-written file write to a temporary name and rename (see journal.hpp).
void write_results(const std::filesystem::path& path, const SweepConfig& config,
                   const SweepSummary& summary, const std::vector<JobOutcome>& outcomes,
                   const Provenance& provenance = {});

// write_results to a temporary name, renamed over `path` (write_atomically): `path` keeps
// its previous content on any failure, which is thrown as IoError naming the file.
void write_results_atomically(const std::filesystem::path& path, const SweepConfig& config,
                              const SweepSummary& summary, const std::vector<JobOutcome>& outcomes,
                              const Provenance& provenance);

// The resolved config stored in a results file (attribute /config), for resume checks.
nlohmann::json read_results_config(const std::filesystem::path& path);

// Opens a results file read-only (include sweep/io/h5.hpp to use the result). Throws
// std::runtime_error naming the file when it is missing, not HDF5, not written by
// vibroshear (root attribute program) or of another layout_version.
h5::File open_results(const std::filesystem::path& path);

}  // namespace vibroshear
