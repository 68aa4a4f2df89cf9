// Checkpoints of a running job: the whole engine state plus the samples taken so
// far, in one binary file written atomically (temporary file, fsync, rename), with a
// checksum so that a torn or foreign file is refused rather than trusted.
#pragma once

#include <cstdint>
#include <filesystem>
#include <optional>

#include "engine/system.hpp"
#include "sweep/config/job.hpp"
#include "sweep/io/io_error.hpp"

namespace vibroshear {

struct JobCheckpoint {
    std::uint64_t job_id = 0;
    std::int64_t step = 0;         // steps done (transient + production)
    double wall_time = 0.0;        // seconds spent so far
    double max_overlap = 0.0;      // largest overlap / d over every step so far (transient included)
    StepSums partial;              // sums of the sample interval in progress
    TimeSeries series;             // production samples so far
    SystemState state;
};

// Writes atomically: `path` holds either the previous checkpoint or this one.
void write_checkpoint(const std::filesystem::path& path, const JobCheckpoint& checkpoint);
// Reads a checkpoint; nullopt when there is none. Throws std::runtime_error naming the
// file when it exists but is damaged or of another format.
std::optional<JobCheckpoint> read_checkpoint(const std::filesystem::path& path);

// write_file_atomically (shared by the journal and the job records): sweep/io/io_error.hpp.

}  // namespace vibroshear
