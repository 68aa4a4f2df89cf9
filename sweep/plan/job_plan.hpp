// The step plan of one job (its time step, transient, samples, checkpoint steps and the
// windows of adaptive production, sweep/run/job_runner.hpp), derived from its scene and run
// lengths alone, and the cost of a job that shards, the schedule and the estimates use.
#pragma once

#include <cstdint>

#include "engine/scene.hpp"
#include "sweep/config/job.hpp"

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

    // Adaptive production (run.target_error > 0; otherwise max_samples == samples).
    bool adaptive = false;
    std::int64_t max_samples = 0;       // the cap's window, in samples
    std::int64_t max_total_steps() const { return transient_steps + max_samples * steps_per_sample; }
    // The first decision point (samples of the base window or the end of an extension,
    // capped at max_samples) after n samples; max_samples when none is left.
    std::int64_t next_decision(std::int64_t n) const;

    // Window lengths in units: vibration periods when frequency > 0, samples when f = 0.
    double frequency = 0;
    double sample_time = 0;             // steps_per_sample * dt
    std::int64_t base_units = 0, extension_units = 0, max_units = 0;
    std::int64_t samples_of_units(std::int64_t units) const;
};

// The production window is the whole number of vibration periods nearest to
// run.production (at least one), to within half a sample interval; so is every window of
// adaptive production.
JobPlan plan_job(const Scene& scene, const RunParams& run);

// Cost of a job in the progress display's model: steps x particles. An adaptive job
// (run.target_error > 0) is counted at its base window (run.production); the display's
// estimate grows while it runs beyond it.
double job_cost(const JobSpec& job);
// The most a job can cost: its window at run.max_production when adaptive, else job_cost.
double job_cost_max(const JobSpec& job);

}  // namespace vibroshear
