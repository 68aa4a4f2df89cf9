// A finished sweep's numbers: the statistics of every job (one run), of every state
// point (its replicas combined), and the sweep-level quantities that need several
// points (mu0 from the reference point, mu/mu0, eps, the phase, the fit of mu = c/u).
// A pure function of the config and the job outcomes, so a results file rebuilt from
// the journal is always the same.
#pragma once

#include <cstdint>
#include <string>
#include <tuple>
#include <unordered_map>
#include <vector>

#include "sweep/config/config.hpp"
#include "sweep/config/job.hpp"
#include "sweep/stats/analysis.hpp"
#include "sweep/stats/statistics.hpp"

namespace vibroshear {

struct JobSummary {
    JobSpec spec;
    JobStatus status = JobStatus::ok;
    std::string status_reason;   // failure reason, or what drifts; empty when ok

    std::size_t point = 0;       // row of its state point in SweepSummary::points

    // statistics of the production window (bootstrap seeded from the job's seed)
    Estimate mu;                 // mean of mu(t): bootstrap error and percentile interval
    Estimate mu_run;             // mu with the run's honest error: widen_for_drift(mu, drift_mu)
    Estimate H;                  // mean of H(t), d
    Estimate sigma_H_over_H;     // std(H)/mean(H)
    DriftCheck drift_mu, drift_H;
    double transient = 0;        // discarded before the window, d/V (as run)
    double mser_transient = 0;   // how much of the window MSER-5 would also discard, d/V (diagnostic)
    double window = 0;           // production window, d/V
    std::string production_stop;  // why production stopped (JobOutcome::production_stop)

    // measured means over the window
    double Fz_top = 0, Fz_bottom = 0;
    double vibration_power = 0;           // time average of -Fz_b v_b
    double vibration_power_estimate = 0;  // p (2/pi) 2 pi f A Lx Ly
    double shear_power = 0;               // mu p V Lx Ly
    double max_overlap = 0;               // / d, largest reached over the whole run
    bool overlap_exceeded = false;        // max_overlap passed the scene's max_overlap (scene.max_overlap)
    int branch = -1;                      // of a bistable point's replicas: 0 dense, 1 dilated; -1 otherwise
    JobEnergy energy;                     // the window's energy account, as run (output.energy)
    double k_n = 0;                       // normal stiffness used (scene.stiffness p d, or raised by auto)
    double predicted_overlap = 0;         // predicted peak overlap / d at k_n (predicted_peak_overlap)

    // derived
    double u = 0, Gamma = 0;
    double mu0 = 0, mu0_err = 0;          // from the pressure's reference point (NaN if none finished)
    Ratio mu_ratio;                       // mu / mu0 (errors of mu_run and of mu0)
    double energy_penalty = 0;            // eq. 1
    Phase phase = Phase::none;            // from this run alone (mu_run's interval); none if failed
    Phase predicted = Phase::no_weakening;

    // H/d histogram over the window
    double hist_lo = 0, hist_hi = 0;
    std::vector<std::int64_t> hist_counts;

    std::int64_t steps = 0;
    double dt = 0;
    double wall_time = 0;
};

// One state point (p, f, A): its replicas combined (combine_runs).
struct PointSummary {
    JobSpec spec;                       // the first replica's spec (the state point's parameters)
    std::vector<std::size_t> jobs;      // rows of its replicas in SweepSummary::jobs, in replica order
    int n_replicas = 0, n_finished = 0, n_failed = 0;
    JobStatus status = JobStatus::ok;   // failed: no replica finished; drifting: a finished one drifts
    bool steady = false;                // at least one replica finished and none drifts

    EnsembleEstimate mu, H, sigma_H_over_H;
    double u = 0, Gamma = 0;
    double mu0 = 0, mu0_err = 0;        // the reference point's mu and its error (NaN if none finished)
    Ratio mu_ratio;
    double energy_penalty = 0;
    Phase phase = Phase::none;
    Phase predicted = Phase::no_weakening;
    double vibration_power = 0;         // mean over finished replicas
    double max_overlap = 0;             // largest over all replicas, failed ones included
    bool overlap_exceeded = false;      // some replica's max_overlap passed scene.max_overlap
    // Decided: a reference point with a finished replica; a vibrated point whose phase is
    // determined (not undetermined, not none), or that is bistable. Adaptive replicas
    // (sweep/plan/adaptive.hpp) stop at a decided point.
    bool decided = false;
    // Bistable: its finished replicas' H_bar fall on two branches (analysis.bistable_gap,
    // bistable_sigmas; docs/model.md §3): the replicas above the gap are "dilated".
    bool bistable = false;
    int n_dilated = 0;                  // replicas on the dilated branch (0 unless bistable)
    double mu_dense = 0, mu_dilated = 0;  // mean mu of each branch's replicas (NaN unless bistable)
    double H_dense = 0, H_dilated = 0;    // mean H_bar of each branch's replicas (NaN unless bistable)
    bool refined = false;               // its frequency was added by grid.refine (not on the grid's axis)
    std::int64_t steps = 0;             // summed over replicas
    double wall_time = 0;               // summed over replicas
};

// Where a point lies against a phase boundary, from its interval (sweep/stats/summary.cpp).
enum class Side : int { unknown = 0, below = 1, above = 2 };

// One phase boundary at one (settings, p, A): the bracket of the first transition in u from
// a point below it to a point above it (points of unknown side between are passed over).
// status: bracketed (u_high / u_low <= grid.refine.ratio), zone (wider, but every point
// between is undetermined at run.replicas.max and neighbours are at most the ratio apart:
// the transition is gradual at this many replicas, and no added frequency narrows it),
// capped (grid.refine added its max_points at this (p, A) first), none (no transition:
// u_low is then the largest u when every point is below, u_high the smallest when every
// point is above, the other NaN), open (a transition wider than the ratio that refinement
// has not finished, or is off).
struct BoundaryRow {
    JobSpec spec;                // the (settings, p, A): a vibrated point's spec of the group
    Boundary boundary = Boundary::weakening;
    double u_low = 0, u_high = 0, Gamma_low = 0, Gamma_high = 0, f_low = 0, f_high = 0;
    std::string status;          // bracketed, zone, capped, none, open
    int points = 0;              // vibrated points of the group
    int refined = 0;             // of them, added by grid.refine
    int transitions = 0;         // changes of side along u among points of known side (1: monotonic)
    std::vector<std::size_t> group;  // rows of the group's vibrated points in SweepSummary::points, by u
    std::size_t low = 0, high = 0;   // rows of the bracketing points (when a transition exists)
};

// Settled: the replica rule runs nothing more at the point (sweep/plan/adaptive.hpp): it is
// decided, none of its replicas finished, or it has run.replicas.max.
inline bool settled(const PointSummary& pt, const SweepConfig& config) {
    return pt.decided || pt.n_finished == 0 || pt.n_replicas >= config.replicas_max;
}

// The side of a point against `boundary`: above or below when its interval says so
// (sweep/stats/boundaries.cpp).
Side boundary_side(const PointSummary& point, Boundary boundary, const PhaseRule& rule);

// The numerical settings a job ran with (the setting axes of the config): points of
// different settings are different points, and each has the reference of its own settings.
inline auto settings_key(const JobSpec& j) {
    return std::make_tuple(j.scene.particles, j.scene.wall_nx, j.scene.wall_ny, j.scene.stiffness,
                           j.scene.auto_stiffness, j.scene.dt_fraction, j.run.production);
}

// The phase boundaries of every (settings, p, A) with vibrated points, from the points'
// summaries (summarise's part; sweep/stats/boundaries.cpp), in the order of each group's
// first point: weakening, then superlubric.
std::vector<BoundaryRow> find_boundaries(const SweepConfig& config, const std::vector<PointSummary>& points);

struct SweepSummary {
    std::vector<JobSummary> jobs;     // in the order of the outcomes given
    std::vector<PointSummary> points; // in the order of their first replica among the jobs
    InverseFit fit;                   // mu = c/u over finished points with Gamma > fit_gamma_min
    std::vector<BoundaryRow> boundaries;  // every (settings, p, A) with vibrated points x both boundaries
    int finished = 0, drifting = 0, failed = 0;
    int phase_compared = 0, phase_agree = 0;  // points with f > 0 whose measured phase is determined
    int undetermined = 0;                     // points with f > 0 whose phase is undetermined
    int bistable = 0;                         // points whose replicas fall on two branches
};

// The statistics of single jobs (bootstraps, drift checks, histograms), kept by job
// identity so that a sweep that rebuilds its results file as jobs finish bootstraps each
// job once, not at every rebuild. Valid for one config (its bootstrap and analysis
// settings): a cache belongs to one sweep's writer.
using JobSummaryCache = std::unordered_map<std::uint64_t, JobSummary>;

// Summarises outcomes (one per job of the grid). Failed jobs keep NaN statistics.
// With a cache, a job found in it is taken from it and a new one is added to it; the
// summary is the same, bit for bit, as without.
SweepSummary summarise(const SweepConfig& config, const std::vector<JobOutcome>& outcomes,
                       JobSummaryCache* cache = nullptr);

}  // namespace vibroshear
