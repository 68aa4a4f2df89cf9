// What `vibroshear check` says of a config before anything runs, shared with the first
// lines of `vibroshear sweep`: the estimate of the hours of the sweep's own schedule, the
// grid values given twice, the predicted peak overlaps past scene.max_overlap and the jobs
// predicted to fail.
#pragma once

#include <string>
#include <vector>

#include "sweep/config/config.hpp"

namespace vibroshear {

// The estimate's default: ns per flowing particle-step of `vibroshear bench` (dense sheared
// default state, one thread) on a loaded 2-core AMD EPYC virtual machine (docs/performance.md).
inline constexpr double bench_ns_per_particle_step = 20.0;

// How much dearer a particle-step of a job's scene is than the default scene's, from the
// engine's own dense states (docs/performance.md, "Each scene"): friction x 1.54, size
// dispersity x 1.92, Hertz contacts x 0.95, their product when combined; 1 for the
// default linear, frictionless, equal spheres. The time step's own change is in job_cost.
double scene_cost_factor(const SceneParams& scene);
// "" for the default scene; else " x 1.54 for this scene (friction)" and the like.
std::string scene_cost_note(const SceneParams& scene);

// The jobs in the sweep's order (sort_in_schedule_order) on `threads` slots (<= 0: all
// cores), each taking job_cost x ns (x scene_cost_factor when `ns_is_default_scene`: ns
// is then the default scene's, as bench_ns_per_particle_step is), each to the first free
// slot: the schedule's end, not just the sum / threads.
struct HoursEstimate {
    int threads = 0;
    double particle_steps = 0;  // the jobs' total cost
    double wall_hours = 0, core_hours = 0;
};
HoursEstimate estimate_hours(const std::vector<JobSpec>& jobs, int threads, double ns_per_particle_step,
                             bool ns_is_default_scene = true);

// One line per value an axis of the grid (or a setting axis) holds more than once, e.g.
// "grid.frequency: 0.5 is given 2 times; its jobs run once". The sweep merges them.
std::vector<std::string> duplicate_grid_values(const SweepConfig& config);

// The warning of `count` state points (or jobs) whose predicted peak overlap is past
// scene.max_overlap (`max_overlap` d), with what to do.
std::string overlap_warning(int count, const std::string& what, double max_overlap);

// True when a job's predicted peak overlap is past its scene.max_overlap.
bool overlap_past_bound(const JobSpec& job);

// Where a calibrated prediction of the peak overlap (docs/model.md (10.2), (10.2b)) is
// known to miss, as the study's lone-run grid and configs/paper_adaptive.json's shards
// measured (docs/accuracy.md, "The overlap bound over a grid"): the band of Gamma, where
// the layer flows under the vibration, that holds every job whose measured peak passed 1.5
// times the prediction (Gamma 0.157 to 4.44 for either model), and the largest
// measured/predicted ratio of the model there.
struct FlowMiss {
    OverlapModel model;
    double gamma_low, gamma_high, ratio;
};
inline constexpr FlowMiss flow_misses[] = {
    {OverlapModel::calibrated, 0.15, 4.5, 3.3},
    {OverlapModel::calibrated_flow, 0.15, 4.5, 2.8},
};
// A note on the state points of "stiffness": "auto" with a calibrated model inside its
// band whose overlap_margin is below the model's ratio (those jobs may pass
// scene.max_overlap and end flagged overlap_exceeded), or "" when there is none.
std::string flow_overlap_note(const std::vector<JobSpec>& jobs);

// Jobs predicted to fail: their predicted peak overlap beyond the failure bound
// (Scene::max_overlap). `jobs`: how many; `points`: one line per state point, e.g.
// "p=1 f=10 A=2: predicted peak overlap 8.34 d beyond the failure bound 0.3 d (...)".
struct FailureForecast {
    int jobs = 0;
    std::vector<std::string> points;
};
FailureForecast forecast_failures(const std::vector<JobSpec>& jobs);

// The kicks of a sweep's kicked jobs (run.start "kicked"), one line per vibrated state
// point: the vibrating plane's velocity just before and after the restart at the
// window's start, and how far its mean height moves, e.g. "p=10 f=1.259 A=1: at the
// window's start (100 d/V, phase 0.89 of a period) the plane's velocity jumps from 6.07
// to 7.91 V, its mean height by -0.63 d"; a transient of whole periods gives no kick and
// its line says so, ending in "no kick". Empty without kicked jobs.
std::vector<std::string> kick_lines(const std::vector<JobSpec>& jobs);

// The first lines of a sweep, printed before any job runs: the jobs in the grid and to
// run, the threads, the estimated hours as `check` computes them at the bench's default
// speed, and check's warnings on the jobs to run. Each line ends in \n.
std::string sweep_start_text(int grid_jobs, const std::vector<JobSpec>& to_run, int threads);

}  // namespace vibroshear
