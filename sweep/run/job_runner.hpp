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
#include "sweep/config/job.hpp"
#include "sweep/plan/job_plan.hpp"
#include "sweep/run/checkpoint.hpp"

namespace vibroshear {

// run.start "dilated" (sweep/config/job.hpp, StartKind): the system's spheres, at their random
// placement, are given random velocities, each component 2 pi f A (V at f = 0) times a
// standard normal number (from the job's seed, stream dilated_start_stream), less their
// mean. Called on a new system, before its first step.
inline constexpr std::uint64_t dilated_start_stream = 7;
void start_dilated(System& system, std::uint64_t seed);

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
