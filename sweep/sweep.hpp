// A whole sweep: the grid's jobs run with OpenMP, one DEM system per thread, longest
// jobs first; finished jobs go to the journal and the results file (see journal.hpp).
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "sweep/config.hpp"
#include "sweep/progress.hpp"

namespace vibroshear {

struct SweepOptions {
    int threads = 0;  // 0: OpenMP's default (all cores)
    ProgressMode progress = ProgressMode::automatic;
    double rebuild_interval = 30.0;  // seconds between rebuilds of the results file while running
};

struct SweepReport {
    int jobs = 0;             // in the grid
    int already_done = 0;     // found in the journal
    int ran = 0;              // finished in this run
    int failed = 0, drifting = 0;  // over the whole sweep
    int phase_compared = 0, phase_agree = 0;  // points whose measured phase is determined, against eqs. 2 and 3
    int phase_undetermined = 0;               // vibrated points whose interval straddles a phase boundary
    std::vector<std::string> failures;  // "p=.. f=.. A=..: reason"
    bool interrupted = false;
    std::string summary_line() const;
};

// Runs (or resumes) the sweep into `out`. Throws on config, journal or I/O errors.
SweepReport run_sweep(const SweepConfig& config, const std::filesystem::path& out, const SweepOptions& options);

// Cost of a job in the progress display's model: steps x particles. An adaptive job
// (run.target_error > 0) is counted at its base window (run.production); the display's
// estimate grows while it runs beyond it.
double job_cost(const JobSpec& job);
// The most a job can cost: its window at run.max_production when adaptive, else job_cost.
double job_cost_max(const JobSpec& job);

// Asks a running sweep to stop at its jobs' next checkpoints (from a signal handler).
void request_stop();

}  // namespace vibroshear
