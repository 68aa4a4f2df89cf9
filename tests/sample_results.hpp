// A small hand-built sweep (config, summary, outcomes) for the results-file tests:
// built directly from the structs, so it depends on neither parse_config nor summarise.
//
// Grid: p in {1, 10}, f in {0.5, 2}, A in {0.1, 1}, with a reference job per pressure.
// Row  job                      status
//  0   p=1  f=0   A=0 (ref)     ok
//  1   p=1  f=0.5 A=0.1         ok
//  2   p=1  f=0.5 A=1           drifting
//  3   p=1  f=2   A=0.1         ok        (p=1 f=2 A=1 has no job)
//  4   p=10 f=0   A=0 (ref)     ok
//  5   p=10 f=0.5 A=0.1         failed    (NaN statistics)
//  6   p=10 f=2   A=1           ok        (p=10 f=0.5 A=1 and f=2 A=0.1 have no job)
// Every number of every job is distinct, so a value in the wrong column or row shows.
// One replica per state point: point i is job i, with numbers of its own (distinct too).
#pragma once

#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

#include "sweep/config/config.hpp"
#include "sweep/config/job.hpp"
#include "sweep/stats/summary.hpp"

namespace vibroshear::testing {

struct SampleSweep {
    SweepConfig config;
    SweepSummary summary;
    std::vector<JobOutcome> outcomes;
};

inline constexpr int sample_bins = 4;

inline SampleSweep make_sample_sweep(bool time_series) {
    struct Point {
        double p, f, A;
        JobStatus status;
    };
    const Point points[] = {
        {1, 0, 0, JobStatus::ok},        {1, 0.5, 0.1, JobStatus::ok}, {1, 0.5, 1, JobStatus::drifting},
        {1, 2, 0.1, JobStatus::ok},      {10, 0, 0, JobStatus::ok},    {10, 0.5, 0.1, JobStatus::failed},
        {10, 2, 1, JobStatus::ok},
    };
    const double nan = std::numeric_limits<double>::quiet_NaN();

    SampleSweep s;
    s.config.run.histogram_bins = sample_bins;
    s.config.output.time_series = time_series;
    s.config.analysis.fit_gamma_min = 0.25;
    s.config.resolved = {{"scene", {{"particles", 3150}, {"restitution", 0.9}}},
                         {"grid", {{"pressure", {1, 10}}, {"frequency", {0, 0.5, 2}}, {"amplitude", {0.1, 1}}}},
                         {"seed", 7},
                         {"output", {{"time_series", time_series}}}};

    double next = 0.0;
    auto unique = [&next] { return next += 0.0625; };  // exact in binary
    for (std::size_t i = 0; i < std::size(points); ++i) {
        const Point& pt = points[i];
        JobSummary j;
        j.spec.id = 0x0123456789abcdefULL + 0x1111ULL * i;
        j.spec.scene.pressure = pt.p;
        j.spec.scene.frequency = pt.f;
        j.spec.scene.amplitude = pt.A;
        j.spec.scene.seed = 100 + i;
        j.spec.reference = pt.f == 0;
        j.status = pt.status;
        const bool failed = pt.status == JobStatus::failed;
        if (failed) j.status_reason = "sphere through a plane, \"bottom\"";
        if (pt.status == JobStatus::drifting) j.status_reason = "H drifts";
        if (!failed) j.production_stop = i % 2 ? "window" : "cap reached: mu drifts (3.2 sigma)";
        for (Estimate* e : {&j.mu, &j.H, &j.sigma_H_over_H}) {
            e->value = failed ? nan : unique();
            e->std_error = failed ? nan : unique();
            e->ci_low = failed ? nan : unique();
            e->ci_high = failed ? nan : unique();
            e->block_length = failed ? nan : unique();
            e->naive_error = failed ? nan : unique();
            e->samples = failed ? 0 : 200 + i;
        }
        for (DriftCheck* d : {&j.drift_mu, &j.drift_H}) {
            d->drifting = pt.status == JobStatus::drifting && d == &j.drift_H;
            d->slope = unique();
            d->change = unique();
            d->sigmas = unique();
        }
        for (double* x : {&j.transient, &j.mser_transient, &j.window, &j.Fz_top, &j.Fz_bottom, &j.vibration_power,
                          &j.vibration_power_estimate, &j.shear_power, &j.max_overlap, &j.u, &j.Gamma, &j.mu0,
                          &j.mu0_err, &j.mu_ratio.value, &j.mu_ratio.error, &j.energy_penalty, &j.hist_lo,
                          &j.hist_hi, &j.dt, &j.wall_time})
            *x = unique();
        j.point = i;
        j.mu_run = j.mu;
        j.mu_run.std_error = failed ? nan : unique();
        j.phase = failed ? Phase::none : static_cast<Phase>(i % 3);
        j.predicted = static_cast<Phase>((i + 1) % 3);
        if (!failed)
            for (int b = 0; b < sample_bins; ++b) j.hist_counts.push_back(static_cast<std::int64_t>(10 * i + b));
        j.steps = 1000000 + static_cast<std::int64_t>(i);

        JobOutcome o;
        o.spec = j.spec;
        o.failed = failed;
        o.failure = j.status_reason;
        o.steps = j.steps;
        o.dt = j.dt;
        o.wall_time = j.wall_time;
        o.window = j.window;
        o.production_stop = j.production_stop;
        for (std::size_t k = 0; k < 3 + i; ++k) {
            o.series.t.push_back(0.05 * static_cast<double>(k + 1));
            o.series.H.push_back(unique());
            o.series.mu.push_back(unique());
            o.series.Fz_top.push_back(unique());
            o.series.Fz_bottom.push_back(unique());
            o.series.power.push_back(unique());
            o.series.max_overlap.push_back(unique());
        }
        PointSummary q;
        q.spec = j.spec;
        q.jobs = {i};
        q.n_replicas = 1;
        q.n_finished = failed ? 0 : 1;
        q.n_failed = failed ? 1 : 0;
        q.status = j.status;
        q.steady = !failed && pt.status == JobStatus::ok;
        for (EnsembleEstimate* e : {&q.mu, &q.H, &q.sigma_H_over_H}) {
            for (double* x : {&e->value, &e->std_error, &e->ci_low, &e->ci_high, &e->spread, &e->within_error})
                *x = failed ? nan : unique();
            e->runs = failed ? 0 : 1;
        }
        for (double* x : {&q.u, &q.Gamma, &q.mu0, &q.mu0_err, &q.mu_ratio.value, &q.mu_ratio.error,
                          &q.energy_penalty, &q.vibration_power, &q.max_overlap, &q.wall_time})
            *x = unique();
        q.u = j.u;
        q.Gamma = j.Gamma;
        q.phase = failed ? Phase::none : static_cast<Phase>((i + 2) % 4);
        q.predicted = j.predicted;
        q.steps = j.steps;
        s.summary.jobs.push_back(j);
        s.summary.points.push_back(q);
        s.outcomes.push_back(o);
    }
    s.summary.fit = {0.125, 0.0078125, 0.5, 3};
    s.summary.finished = 6;
    s.summary.drifting = 1;
    s.summary.failed = 1;
    s.summary.phase_compared = 4;
    s.summary.phase_agree = 2;
    s.summary.undetermined = 1;
    return s;
}

}  // namespace vibroshear::testing
