// The numbers of a finished sweep, computed from the config and the job outcomes only.
//
// Choices written down here (the results schema documents them for users):
// - A job that the runner did not flag as failed but whose window holds fewer than
//   2 samples has no statistics; it is reported as failed with that reason.
// - Failed jobs keep NaN statistics; their parameters (u, Gamma, the predicted phase,
//   the study's power estimate), steps, dt, wall time and the runner's record of the
//   largest overlap (what often explains the failure) are still reported. Their phase
//   field stays "no weakening" and means nothing: the status says failed.
// - mu0 comes from the first reference job (f = 0) with exactly the same pressure,
//   drifting or not (its status is in the file); NaN if it failed or is missing.
//   For the reference itself mu/mu0 is identically 1 (error 0) and its phase is
//   "no weakening" by definition.
// - finished counts ok and drifting jobs (both ran their whole window); drifting and
//   failed count those statuses. A phase is compared with the prediction for finished
//   non-reference jobs with f > 0, a finite mu and a usable mu0.
// - mser_transient is the larger of the MSER-5 cuts of mu and H, in d/V.
#include "sweep/summary.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <string>

namespace vibroshear {

namespace {

constexpr double nan = std::numeric_limits<double>::quiet_NaN();

// Independent bootstrap streams of one job.
enum Stream : std::uint64_t { stream_mu = 1, stream_H = 2, stream_sigma_H = 3 };

Estimate nan_estimate(std::size_t samples) {
    Estimate e;
    e.value = e.std_error = e.ci_low = e.ci_high = e.block_length = e.naive_error = nan;
    e.samples = samples;
    return e;
}

DriftCheck nan_drift() {
    DriftCheck d;
    d.slope = d.slope_error = d.change = d.sigmas = nan;
    return d;
}

void check_series(const JobOutcome& o) {
    const TimeSeries& s = o.series;
    const std::size_t n = s.size();
    auto same = [&](const std::vector<double>& v, const char* name) {
        if (v.size() != n)
            throw std::invalid_argument("summarise: job " + std::to_string(o.spec.id) + " has " +
                                        std::to_string(v.size()) + " samples of " + name + " for " +
                                        std::to_string(n) + " times");
    };
    same(s.H, "H");
    same(s.mu, "mu");
    same(s.Fz_top, "Fz_top");
    same(s.Fz_bottom, "Fz_bottom");
    same(s.power, "power");
    same(s.max_overlap, "max_overlap");
}

// "mu drifts by -0.012 over the window (4.1 sigma)"
std::string drift_reason(const char* name, const char* unit, const DriftCheck& d) {
    char buf[160];
    std::snprintf(buf, sizeof buf, "%s drifts by %.3g%s over the window (%.1f sigma)", name, d.change, unit,
                  d.sigmas);
    return buf;
}

void mark_failed(JobSummary& js, std::string reason, double max_overlap) {
    js.status = JobStatus::failed;
    js.status_reason = std::move(reason);
    js.mu = js.H = js.sigma_H_over_H = nan_estimate(js.mu.samples);
    js.drift_mu = js.drift_H = nan_drift();
    js.mser_transient = nan;
    js.Fz_top = js.Fz_bottom = js.vibration_power = js.shear_power = nan;
    js.max_overlap = max_overlap;
    js.mu0 = js.mu0_err = nan;
    js.mu_ratio = {nan, nan};
    js.energy_penalty = nan;
    js.hist_lo = js.hist_hi = nan;
    js.hist_counts.clear();
}

// Statistics of one finished job's production window.
void measure(JobSummary& js, const JobOutcome& o, const SweepConfig& config, double area) {
    const TimeSeries& s = o.series;
    const std::uint64_t seed = o.spec.scene.seed;
    auto options = [&](Stream stream) {
        return BootstrapOptions{config.bootstrap.resamples, config.bootstrap.confidence, derive_seed(seed, stream)};
    };
    js.mu = bootstrap_mean(s.mu, options(stream_mu));
    js.H = bootstrap_mean(s.H, options(stream_H));
    js.sigma_H_over_H = bootstrap(
        s.H, [](std::span<const double> h) { return standard_deviation(h) / mean(h); }, options(stream_sigma_H));

    js.drift_mu = check_drift(s.t, s.mu, config.analysis.drift_sigmas);
    js.drift_H = check_drift(s.t, s.H, config.analysis.drift_sigmas);
    std::string reason;
    if (js.drift_mu.drifting) reason = drift_reason("mu", "", js.drift_mu);
    if (js.drift_H.drifting) reason += (reason.empty() ? "" : "; ") + drift_reason("H", " d", js.drift_H);
    js.status = reason.empty() ? JobStatus::ok : JobStatus::drifting;
    js.status_reason = reason;
    js.mser_transient =
        static_cast<double>(std::max(js.drift_mu.mser_cut, js.drift_H.mser_cut)) * o.spec.run.sample_interval;

    js.Fz_top = mean(s.Fz_top);
    js.Fz_bottom = mean(s.Fz_bottom);
    js.vibration_power = mean(s.power);
    constexpr double V = 1.0;  // shearing speed, the unit of velocity
    js.shear_power = js.mu.value * o.spec.scene.pressure * V * area;
    js.max_overlap = *std::max_element(s.max_overlap.begin(), s.max_overlap.end());

    // H/d histogram over the observed range; a constant H gets a unit-wide range.
    const auto [lo, hi] = std::minmax_element(s.H.begin(), s.H.end());
    js.hist_lo = *lo;
    js.hist_hi = *hi;
    if (js.hist_hi == js.hist_lo) {
        js.hist_lo -= 0.5;
        js.hist_hi += 0.5;
    }
    js.hist_counts = histogram(s.H, js.hist_lo, js.hist_hi, config.run.histogram_bins);
}

}  // namespace

SweepSummary summarise(const SweepConfig& config, const std::vector<JobOutcome>& outcomes) {
    SweepSummary sweep;
    sweep.jobs.reserve(outcomes.size());

    for (const JobOutcome& o : outcomes) {
        JobSummary js;
        js.spec = o.spec;
        const SceneParams& sc = o.spec.scene;
        // Lx Ly = nx d * ny (sqrt 3 / 2) d
        const double area = static_cast<double>(sc.wall_nx) * static_cast<double>(sc.wall_ny) *
                            std::numbers::sqrt3 / 2.0;
        js.u = velocity_amplitude(sc.frequency, sc.amplitude);
        js.Gamma = vibration_intensity(sc.pressure, sc.frequency, sc.amplitude);
        js.predicted = predicted_phase(sc.pressure, sc.frequency, sc.amplitude);
        js.vibration_power_estimate = vibration_power_estimate(sc.pressure, sc.frequency, sc.amplitude, area);
        js.window = o.window;
        js.transient = o.spec.run.transient;
        js.steps = o.steps;
        js.dt = o.dt;
        js.wall_time = o.wall_time;
        js.mu.samples = o.series.size();

        if (o.failed) {
            std::string reason = o.failure;
            if (reason.empty()) {
                char buf[96];
                std::snprintf(buf, sizeof buf, "failed at t = %.6g d/V (no reason recorded)", o.failure_time);
                reason = buf;
            }
            mark_failed(js, std::move(reason), o.max_overlap);
        } else {
            check_series(o);
            if (o.series.size() < 2) {
                mark_failed(js,
                            "production window holds " + std::to_string(o.series.size()) +
                                " samples; its statistics need at least 2",
                            o.max_overlap);
            } else {
                measure(js, o, config, area);
            }
        }
        sweep.jobs.push_back(std::move(js));
    }

    // mu0 of each pressure: the first reference job with exactly that pressure.
    auto reference_of = [&](double pressure) -> const JobSummary* {
        for (const JobSummary& r : sweep.jobs)
            if (r.spec.reference && r.spec.scene.pressure == pressure) return &r;
        return nullptr;
    };
    const double eta = config.analysis.efficiency;
    for (JobSummary& js : sweep.jobs) {
        if (js.status == JobStatus::failed) continue;
        const SceneParams& sc = js.spec.scene;
        if (js.spec.reference) {
            js.mu0 = js.mu.value;
            js.mu0_err = js.mu.std_error;
            js.mu_ratio = {1.0, 0.0};
            js.phase = Phase::no_weakening;
        } else {
            const JobSummary* ref = reference_of(sc.pressure);
            const bool usable = ref != nullptr && ref->status != JobStatus::failed;
            js.mu0 = usable ? ref->mu.value : nan;
            js.mu0_err = usable ? ref->mu.std_error : nan;
            js.mu_ratio = friction_ratio(js.mu.value, js.mu.std_error, js.mu0, js.mu0_err);
            js.phase = classify_phase(js.mu.value, js.mu.std_error, js.mu0, js.mu0_err, config.analysis.phase);
        }
        js.energy_penalty = energy_penalty(js.mu.value, js.mu0, sc.pressure, sc.frequency, sc.amplitude, eta);
    }

    // Sweep-level counts, the comparison with eqs. 2-3 and the fit of mu = c/u.
    std::vector<double> fit_u, fit_mu, fit_err;
    for (const JobSummary& js : sweep.jobs) {
        if (js.status == JobStatus::failed) {
            ++sweep.failed;
            continue;
        }
        ++sweep.finished;
        if (js.status == JobStatus::drifting) ++sweep.drifting;
        const double f = js.spec.scene.frequency;
        if (!js.spec.reference && f > 0 && std::isfinite(js.mu.value) && js.mu0 > 0) {
            ++sweep.phase_compared;
            if (js.phase == js.predicted) ++sweep.phase_agree;
        }
        if (f > 0 && js.Gamma > config.analysis.fit_gamma_min) {
            fit_u.push_back(js.u);
            fit_mu.push_back(js.mu.value);
            fit_err.push_back(js.mu.std_error);
        }
    }
    sweep.fit = fit_inverse_velocity(fit_u, fit_mu, fit_err);
    return sweep;
}

}  // namespace vibroshear
