// Runs one job: the transient, then the production window in samples, checkpointing
// at fixed steps so that an interrupted job continues bit for bit.
#pragma once

#include <atomic>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "engine/system.hpp"
#include "sweep/checkpoint.hpp"
#include "sweep/job.hpp"

namespace vibroshear {

// The step plan of a job, derived from its scene and run lengths alone.
struct JobPlan {
    double dt = 0;
    std::int64_t transient_steps = 0;
    std::int64_t steps_per_sample = 0;
    std::int64_t samples = 0;
    std::int64_t checkpoint_steps = 0;  // a checkpoint every this many steps (from step 0)
    double window = 0;                  // samples * steps_per_sample * dt
    std::int64_t total_steps() const { return transient_steps + samples * steps_per_sample; }
};

// The production window is the whole number of vibration periods nearest to
// run.production (at least one), to within half a sample interval.
JobPlan plan_job(const Scene& scene, const RunParams& run);

// What the runner reports while it works (all optional).
struct JobHooks {
    std::function<void(const JobCheckpoint&)> checkpoint;      // at every checkpoint step
    std::function<void(std::int64_t step, std::int64_t total)> progress;  // after each sample interval
    // Snapshot of the spheres and both planes, at the requested production times.
    std::function<void(const System&, double production_time)> snapshot;
    std::vector<double> snapshot_times;  // d/V from the start of production
    const std::atomic<bool>* stop = nullptr;  // set: stop at the next checkpoint step and return nullopt
};

// Runs (or continues from `resume`) the job. Returns its outcome, or nullopt when
// stopped through hooks.stop (a checkpoint was written just before).
std::optional<JobOutcome> run_job(const JobSpec& spec, const std::optional<JobCheckpoint>& resume,
                                  const JobHooks& hooks);

}  // namespace vibroshear
