// One finished job's outcome as a small HDF5 file: the journal's unit of record.
#pragma once

#include <filesystem>

#include "sweep/job.hpp"

namespace vibroshear {

// Writes `outcome` to `path` (overwrites). Not atomic by itself: see journal.hpp.
void write_job_record(const std::filesystem::path& path, const JobOutcome& outcome);
// Reads it back exactly (bitwise equal doubles). Throws std::runtime_error naming the file.
JobOutcome read_job_record(const std::filesystem::path& path);

}  // namespace vibroshear
