// `vibroshear status OUT.h5`: what a sweep has done, read from its journal alone (no
// lock taken, nothing written), so it works from another shell while the sweep runs.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "sweep/config/job.hpp"

namespace vibroshear {

enum class JobState { finished, failed, running, interrupted, left };

struct JobStatusLine {
    JobSpec job;
    JobState state = JobState::left;
    std::string detail;  // failed: the reason; running/interrupted: its last checkpoint
};

struct SweepStatus {
    std::filesystem::path results;
    int jobs = 0, finished = 0, failed = 0, running = 0, interrupted = 0, left = 0;
    bool adaptive = false;       // adaptive replicas or refinement: `jobs` counts the rounds planned so far
    int rounds = 0;              // adaptive rounds planned after the grid's (SweepPlan::rounds)
    bool complete = false;       // every planned job finished and no round adds more
    bool sweep_running = false;  // the journal's lock is held by a live process
    std::string holder;          // "pid 1234 on host" of that process
    std::vector<JobStatusLine> lines;  // every job of the grid, in grid order
    // The report: a count line, who runs the sweep, then one line per running,
    // interrupted or failed job.
    std::string text() const;
};

// The status of the sweep of `results` (OUT.h5, or its journal folder OUT.h5.journal):
// the jobs of the journal's config (a --shard's share for a shard), each finished or
// failed (a record), running (marked started by a live sweep, or holding a checkpoint),
// interrupted (so marked, or with a checkpoint, and no sweep running) or left. Throws
// std::runtime_error naming the path when there is no journal.
SweepStatus sweep_status(const std::filesystem::path& results);

}  // namespace vibroshear
