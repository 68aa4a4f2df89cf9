// The results file (layout in results_schema/README.md): one HDF5 file per sweep,
// rebuilt whole from the config and the job outcomes.
#pragma once

#include <filesystem>
#include <vector>

#include "sweep/config/config.hpp"
#include "sweep/config/job.hpp"
#include "sweep/stats/summary.hpp"

namespace vibroshear {

namespace h5 {
class File;
}

// Version of the layout written (root attribute layout_version).
inline constexpr int results_layout_version = 1;

// Provenance of this process, written as root attributes of every results file it
// writes (with the time of writing, the host and the build): the command line (set once
// by main) and the threads the sweep runs (set by run_sweep; 0 when unknown).
void set_provenance_command_line(std::string command_line);
void set_provenance_threads(int threads);
// A file computed from another sweep's records instead of run (`vibroshear rewindow`): the
// source and how, written as root attribute derived_from (absent when empty, the default).
void set_provenance_derived_from(std::string source);

// Writes the whole results file at `path` (overwriting it). Callers that must never
// leave a half-written file write to a temporary name and rename (see journal.hpp).
void write_results(const std::filesystem::path& path, const SweepConfig& config,
                   const SweepSummary& summary, const std::vector<JobOutcome>& outcomes);

// write_results to a temporary name, renamed over `path` (write_atomically): `path` keeps
// its previous content on any failure, which is thrown as IoError naming the file.
void write_results_atomically(const std::filesystem::path& path, const SweepConfig& config,
                              const SweepSummary& summary, const std::vector<JobOutcome>& outcomes);

// The resolved config stored in a results file (attribute /config), for resume checks.
nlohmann::json read_results_config(const std::filesystem::path& path);

// Opens a results file read-only (include sweep/io/h5.hpp to use the result). Throws
// std::runtime_error naming the file when it is missing, not HDF5, not written by
// vibroshear (root attribute program) or of another layout_version.
h5::File open_results(const std::filesystem::path& path);

// This machine's host name (gethostname; "unknown" when it has none).
std::string host_name();

}  // namespace vibroshear
