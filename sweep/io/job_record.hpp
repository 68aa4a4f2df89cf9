// One finished job's outcome as a small HDF5 file: the journal's unit of record.
#pragma once

#include <cstdint>
#include <filesystem>

#include "sweep/config/job.hpp"

namespace vibroshear {

// Writes `outcome` to `path` (overwrites) atomically: built in memory, written to
// `path`.tmp, synced and renamed. Throws IoError (sweep/io/io_error.hpp) when it cannot.
void write_job_record(const std::filesystem::path& path, const JobOutcome& outcome);
// Reads it back exactly (bitwise equal doubles). Throws std::runtime_error naming the file
// when it is not a readable record, or its checksum (when it has one: records written
// before the checksum existed have none) does not match its contents.
JobOutcome read_job_record(const std::filesystem::path& path);
// The checksum a record of `outcome` carries (attribute "checksum", see job_record.cpp).
std::uint64_t job_record_checksum(const JobOutcome& outcome);

}  // namespace vibroshear
