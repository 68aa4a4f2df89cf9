// Runs one job: the transient, then the production window in samples, checkpointing
// at fixed steps so that an interrupted job continues bit for bit.
//
// Adaptive production (run.target_error > 0): after the usual window (run.production in
// whole vibration periods) the job goes on in extensions of a quarter of that window,
// rounded up to whole periods (to whole samples when f = 0), until both
//   - neither mu(t) nor H(t) drifts (check_drift at adaptive_drift_sigmas), and
//   - the error of mean(mu), sqrt(2 tau_int var(mu) / n) (tau_int from
//     integrated_autocorrelation_time), is at most target_error * max(|mean mu|, 0.01)
//     (the floor 0.01, the superlubric threshold, so that a point with mu -> 0 is not
//     held to an ever smaller absolute error and does not always run to the cap),
// or the window reaches run.max_production (rounded like run.production, and never
// shorter than the base window). The decision is taken only at the end of the base
// window and of each extension, from the samples alone: the run is deterministic, and a
// job resumed from a checkpoint (which holds the samples) continues as an uninterrupted one.
#pragma once

#include <atomic>
#include <functional>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "engine/system.hpp"
#include "sweep/checkpoint.hpp"
#include "sweep/job.hpp"

namespace vibroshear {

// run.start "dilated" (sweep/job.hpp, StartKind): the system's spheres, at their random
// placement, are given random velocities, each component 2 pi f A (V at f = 0) times a
// standard normal number (from the job's seed, stream dilated_start_stream), less their
// mean. Called on a new system, before its first step.
inline constexpr std::uint64_t dilated_start_stream = 7;
void start_dilated(System& system, std::uint64_t seed);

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

// The drift test of adaptive production, in standard errors of the trend (the sweep's
// analysis.drift_sigmas default; the runner does not see the analysis settings).
inline constexpr double adaptive_drift_sigmas = 3.0;

// The error of mean(x) that adaptive production compares with its target:
// sqrt(2 tau_int var(x) / n); infinite with fewer than 2 samples.
double mean_error(std::span<const double> x);

// What an adaptive job still lacks after the samples so far ("mu drifts (3.4 sigma)",
// "error of mean mu 0.0021 > 0.0010 (target_error 0.05 x max(|mu| 0.02, 0.01))", joined by
// "; "); empty when no drift and the error target is met.
std::string unmet_targets(const TimeSeries& series, double target_error);

// The production window is the whole number of vibration periods nearest to
// run.production (at least one), to within half a sample interval; so is every window of
// adaptive production.
JobPlan plan_job(const Scene& scene, const RunParams& run);

// Where a job's time went in this run of it (seconds of the worker's clock; not kept
// across resumed pieces): the engine's steps, and the checkpoints (saving the state and
// writing it). The rest of the job's time is its setup and its health checks and samples.
struct JobTiming {
    double engine = 0;
    double checkpoints = 0;
};

// What the runner reports while it works (all optional).
struct JobHooks {
    std::function<void(const JobCheckpoint&)> checkpoint;      // at every checkpoint step
    // After each sample interval; total: the steps planned so far (it grows when an
    // adaptive job extends its window).
    std::function<void(std::int64_t step, std::int64_t total)> progress;
    // Snapshot of the spheres and both planes, at the requested production times: the time
    // asked for (an entry of snapshot_times) and the production time of the step it is
    // taken at (the nearest whole time step, which may differ from it by up to dt/2).
    std::function<void(const System&, double requested_time, double production_time)> snapshot;
    std::vector<double> snapshot_times;  // d/V from the start of production
    const std::atomic<bool>* stop = nullptr;  // set: stop at the next checkpoint step and return nullopt
    bool energy = false;  // keep the energy account over the production window (output.energy)
    JobTiming* timing = nullptr;  // set: the runner adds its engine and checkpoint seconds to it
};

// Runs (or continues from `resume`) the job. Returns its outcome, or nullopt when
// stopped through hooks.stop (a checkpoint was written just before).
std::optional<JobOutcome> run_job(const JobSpec& spec, const std::optional<JobCheckpoint>& resume,
                                  const JobHooks& hooks);

}  // namespace vibroshear
