// The numbers of a finished sweep, computed from the config and the job outcomes only.
//
// Choices written down here (the results schema documents them for users):
// - A job that the runner did not flag as failed but whose window holds fewer than
//   2 samples has no statistics; it is reported as failed with that reason.
// - Failed jobs keep NaN statistics; their parameters (u, Gamma, the predicted phase,
//   the study's power estimate), steps, dt, wall time and the runner's record of the
//   largest overlap (what often explains the failure) are still reported. Their phase
//   is none.
// - A state point's replicas are combined by combine_runs (sweep/stats/statistics.hpp) over
//   the replicas that finished; a point none of whose replicas finished has NaN
//   statistics and phase none.
// - mu0 comes from the first reference point (f = 0) with exactly the same pressure
//   and numerical settings (particles, walls, stiffness, dt_fraction, production),
//   its replicas combined, drifting or not; NaN if none of them finished. For the
//   reference point itself mu/mu0 is identically 1 (error 0) and its phase is
//   "no weakening" by definition; a reference replica's mu/mu0 is its mu over that
//   mean (error of the replica only).
// - finished counts ok and drifting jobs (both ran their whole window); drifting and
//   failed count those statuses. A phase is compared with the prediction for finished
//   non-reference jobs with f > 0, a finite mu and a usable mu0.
// - mser_transient is the larger of the MSER-5 cuts of mu and H, in d/V.
#include "sweep/stats/summary.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <map>
#include <tuple>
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
    if (const SeriesField* f = unequal_series_field(s))
        throw std::invalid_argument("summarise: job " + std::to_string(o.spec.id) + " has " +
                                    std::to_string((s.*f->member).size()) + " samples of " + f->name + " for " +
                                    std::to_string(s.size()) + " times");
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
    js.mu = js.mu_run = js.H = js.sigma_H_over_H = nan_estimate(js.mu.samples);
    js.phase = Phase::none;
    js.drift_mu = js.drift_H = nan_drift();
    js.mser_transient = nan;
    js.Fz_top = js.Fz_bottom = js.vibration_power = js.shear_power = nan;
    js.max_overlap = max_overlap;
    js.overlap_exceeded = max_overlap > js.spec.scene.max_overlap;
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
    // A vibrated run's means over whole periods, with whole-period batch means' errors
    // (period_batch_mean) where the window holds enough batches; else the bootstrap.
    const double f = o.spec.scene.frequency;
    const auto mean_of = [&](const std::vector<double>& x, Stream stream) {
        if (f > 0 && config.bootstrap.period_batches)
            if (const auto e = period_batch_mean(s.t, x, 1.0 / f, config.bootstrap.confidence)) return *e;
        return bootstrap_mean(x, options(stream));
    };
    js.mu = mean_of(s.mu, stream_mu);
    js.H = mean_of(s.H, stream_H);
    js.sigma_H_over_H = bootstrap(
        s.H, [](std::span<const double> h) { return standard_deviation(h) / mean(h); }, options(stream_sigma_H));

    js.drift_mu = check_drift(s.t, s.mu, config.analysis.drift_sigmas);
    js.drift_H = check_drift(s.t, s.H, config.analysis.drift_sigmas);
    js.mu_run = widen_for_drift(js.mu, js.drift_mu, config.bootstrap.confidence);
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
    js.max_overlap = std::max(o.max_overlap, *std::max_element(s.max_overlap.begin(), s.max_overlap.end()));
    js.overlap_exceeded = js.max_overlap > o.spec.scene.max_overlap;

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

// The state points of the jobs: replicas share (settings, p, f, A, reference); a point's
// row is that of its first replica among the jobs, its replicas in replica order.
void group_points(SweepSummary& sweep) {
    std::map<std::tuple<decltype(settings_key(JobSpec{})), double, double, double, bool>, std::size_t> index;
    for (std::size_t row = 0; row < sweep.jobs.size(); ++row) {
        JobSummary& js = sweep.jobs[row];
        const SceneParams& sc = js.spec.scene;
        const auto key = std::make_tuple(settings_key(js.spec), sc.pressure, sc.frequency, sc.amplitude, js.spec.reference);
        auto [it, added] = index.try_emplace(key, sweep.points.size());
        if (added) {
            PointSummary pt;
            pt.spec = js.spec;
            pt.u = js.u;
            pt.Gamma = js.Gamma;
            pt.predicted = js.predicted;
            sweep.points.push_back(std::move(pt));
        }
        js.point = it->second;
        sweep.points[it->second].jobs.push_back(row);
    }
    for (PointSummary& pt : sweep.points) {
        std::stable_sort(pt.jobs.begin(), pt.jobs.end(), [&sweep](std::size_t a, std::size_t b) {
            return sweep.jobs[a].spec.replica < sweep.jobs[b].spec.replica;
        });
        pt.spec = sweep.jobs[pt.jobs.front()].spec;
    }
}

// A point's replicas combined: the honest estimates of mu, H and sigma_H/H, counts,
// status, summed cost, the mean vibration power and the largest overlap.
void combine_point(PointSummary& pt, const std::vector<JobSummary>& jobs, double confidence) {
    std::vector<Estimate> mu, H, sigma;
    double power = 0;
    pt.n_replicas = static_cast<int>(pt.jobs.size());
    bool drifts = false;
    for (const std::size_t row : pt.jobs) {
        const JobSummary& js = jobs[row];
        pt.steps += js.steps;
        pt.wall_time += js.wall_time;
        if (std::isfinite(js.max_overlap)) pt.max_overlap = std::max(pt.max_overlap, js.max_overlap);
        if (js.status == JobStatus::failed) {
            ++pt.n_failed;
            continue;
        }
        ++pt.n_finished;
        drifts = drifts || js.status == JobStatus::drifting;
        mu.push_back(js.mu_run);
        H.push_back(widen_for_drift(js.H, js.drift_H, confidence));
        sigma.push_back(js.sigma_H_over_H);
        power += js.vibration_power;
    }
    for (const std::size_t row : pt.jobs) pt.overlap_exceeded = pt.overlap_exceeded || jobs[row].overlap_exceeded;
    pt.mu = combine_runs(mu, confidence);
    pt.H = combine_runs(H, confidence);
    pt.sigma_H_over_H = combine_runs(sigma, confidence);
    pt.status = pt.n_finished == 0 ? JobStatus::failed : drifts ? JobStatus::drifting : JobStatus::ok;
    pt.steady = pt.n_finished > 0 && !drifts;
    pt.vibration_power = pt.n_finished > 0 ? power / pt.n_finished : nan;
    pt.mu0 = pt.mu0_err = pt.energy_penalty = nan;
    pt.mu_ratio = {nan, nan};
}

// Two branches among a point's finished replicas: their H_bar sorted, the widest gap
// that is wider than rule.bistable_gap times the mean H_bar below it and than
// rule.bistable_sigmas combined errors of the two runs beside it splits them (dense
// below, dilated above). Marks the point and its replicas; nothing when there is no such gap.
void find_branches(PointSummary& pt, std::vector<JobSummary>& jobs, const AnalysisParams& rule, double confidence) {
    pt.n_dilated = 0;
    pt.mu_dense = pt.mu_dilated = pt.H_dense = pt.H_dilated = nan;
    std::vector<std::size_t> rows;
    for (const std::size_t row : pt.jobs)
        if (jobs[row].status != JobStatus::failed && std::isfinite(jobs[row].H.value)) rows.push_back(row);
    if (rows.size() < 2) return;
    std::stable_sort(rows.begin(), rows.end(),
                     [&jobs](std::size_t a, std::size_t b) { return jobs[a].H.value < jobs[b].H.value; });
    double best = 0, below_sum = 0;
    std::size_t split = 0;  // replicas [0, split) dense
    for (std::size_t k = 0; k + 1 < rows.size(); ++k) {
        const JobSummary& a = jobs[rows[k]];
        const JobSummary& b = jobs[rows[k + 1]];
        below_sum += a.H.value;
        const double gap = b.H.value - a.H.value;
        const double ea = widen_for_drift(a.H, a.drift_H, confidence).std_error;
        const double eb = widen_for_drift(b.H, b.drift_H, confidence).std_error;
        const double combined = std::sqrt(ea * ea + eb * eb);
        const double below_mean = below_sum / static_cast<double>(k + 1);
        if (gap > rule.bistable_gap * below_mean && gap > rule.bistable_sigmas * combined && gap > best) {
            best = gap;
            split = k + 1;
        }
    }
    if (split == 0) return;
    pt.bistable = true;
    double mu_lo = 0, mu_hi = 0, h_lo = 0, h_hi = 0;
    for (std::size_t k = 0; k < rows.size(); ++k) {
        JobSummary& js = jobs[rows[k]];
        js.branch = k < split ? 0 : 1;
        (k < split ? mu_lo : mu_hi) += js.mu.value;
        (k < split ? h_lo : h_hi) += js.H.value;
    }
    const double n_lo = static_cast<double>(split), n_hi = static_cast<double>(rows.size() - split);
    pt.n_dilated = static_cast<int>(rows.size() - split);
    pt.mu_dense = mu_lo / n_lo;
    pt.mu_dilated = mu_hi / n_hi;
    pt.H_dense = h_lo / n_lo;
    pt.H_dilated = h_hi / n_hi;
}

}  // namespace

SweepSummary summarise(const SweepConfig& config, const std::vector<JobOutcome>& outcomes,
                       JobSummaryCache* cache) {
    SweepSummary sweep;
    sweep.jobs.reserve(outcomes.size());

    for (const JobOutcome& o : outcomes) {
        if (cache != nullptr) {
            if (const auto hit = cache->find(o.spec.id); hit != cache->end()) {
                sweep.jobs.push_back(hit->second);
                continue;
            }
        }
        JobSummary js;
        js.spec = o.spec;
        const SceneParams& sc = o.spec.scene;
        // Lx Ly = nx d * ny (sqrt 3 / 2) d
        const double area = static_cast<double>(sc.wall_nx) * static_cast<double>(sc.wall_ny) *
                            std::numbers::sqrt3 / 2.0;
        const Scene scene = make_scene(sc);
        js.k_n = scene.k_n;
        js.predicted_overlap = scene.predicted_overlap;
        js.u = velocity_amplitude(sc.frequency, sc.amplitude);
        js.Gamma = vibration_intensity(sc.pressure, sc.frequency, sc.amplitude);
        js.predicted = predicted_phase(sc.pressure, sc.frequency, sc.amplitude);
        js.vibration_power_estimate = vibration_power_estimate(sc.pressure, sc.frequency, sc.amplitude, area);
        js.window = o.window;
        js.production_stop = o.production_stop;
        js.transient = o.spec.run.transient;
        js.steps = o.steps;
        js.dt = o.dt;
        js.wall_time = o.wall_time;
        js.energy = o.energy;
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
        if (cache != nullptr) cache->emplace(o.spec.id, js);
        sweep.jobs.push_back(std::move(js));
    }

    group_points(sweep);
    const double confidence = config.bootstrap.confidence;
    for (PointSummary& pt : sweep.points) {
        combine_point(pt, sweep.jobs, confidence);
        find_branches(pt, sweep.jobs, config.analysis, confidence);
        const double f = pt.spec.scene.frequency;
        pt.refined = !pt.spec.reference && std::find(config.frequency.values.begin(), config.frequency.values.end(), f) ==
                                               config.frequency.values.end();
    }

    // mu0 of each pressure: the first reference point with exactly that pressure and settings.
    auto reference_of = [&](const JobSpec& spec) -> const PointSummary* {
        for (const PointSummary& r : sweep.points)
            if (r.spec.reference && r.spec.scene.pressure == spec.scene.pressure &&
                settings_key(r.spec) == settings_key(spec))
                return &r;
        return nullptr;
    };
    const double eta = config.analysis.efficiency;
    const PhaseRule& rule = config.analysis.phase;
    for (PointSummary& pt : sweep.points) {
        const SceneParams& sc = pt.spec.scene;
        const PointSummary* ref = reference_of(pt.spec);
        const bool usable = ref != nullptr && ref->n_finished > 0;
        pt.mu0 = usable ? ref->mu.value : nan;
        pt.mu0_err = usable ? ref->mu.std_error : nan;
        // Every replica of the point takes the point's mu0.
        for (const std::size_t row : pt.jobs) {
            JobSummary& js = sweep.jobs[row];
            if (js.status == JobStatus::failed) continue;
            js.mu0 = pt.mu0;
            js.mu0_err = pt.mu0_err;
            if (js.spec.reference) {
                js.mu_ratio = friction_ratio(js.mu_run.value, js.mu_run.std_error, pt.mu0, 0.0);
                js.phase = Phase::no_weakening;
            } else {
                js.mu_ratio = friction_ratio(js.mu_run.value, js.mu_run.std_error, pt.mu0, pt.mu0_err);
                js.phase = classify_phase({js.mu_run.value, js.mu_run.std_error, js.mu_run.ci_low, js.mu_run.ci_high,
                                           pt.mu0, pt.mu0_err},
                                          rule);
            }
            js.energy_penalty = energy_penalty(js.mu.value, pt.mu0, sc.pressure, sc.frequency, sc.amplitude, eta);
        }
        if (pt.n_finished == 0) continue;
        if (pt.spec.reference) {
            pt.mu_ratio = {1.0, 0.0};
            pt.phase = Phase::no_weakening;
        } else {
            pt.mu_ratio = friction_ratio(pt.mu.value, pt.mu.std_error, pt.mu0, pt.mu0_err);
            pt.phase = classify_phase({pt.mu.value, pt.mu.std_error, pt.mu.ci_low, pt.mu.ci_high, pt.mu0, pt.mu0_err},
                                      rule);
        }
        pt.energy_penalty = energy_penalty(pt.mu.value, pt.mu0, sc.pressure, sc.frequency, sc.amplitude, eta);
        pt.decided = pt.spec.reference ? pt.n_finished > 0 : pt.bistable || (pt.phase != Phase::undetermined && pt.phase != Phase::none);
    }

    // Sweep-level counts (jobs), the comparison with eqs. 2-3 and the fit of mu = c/u (points).
    for (const JobSummary& js : sweep.jobs) {
        if (js.status == JobStatus::failed) {
            ++sweep.failed;
            continue;
        }
        ++sweep.finished;
        if (js.status == JobStatus::drifting) ++sweep.drifting;
    }
    std::vector<double> fit_u, fit_mu, fit_err;
    for (const PointSummary& pt : sweep.points) {
        if (pt.n_finished == 0) continue;
        const double f = pt.spec.scene.frequency;
        if (!pt.spec.reference && f > 0 && std::isfinite(pt.mu.value)) {
            if (pt.phase == Phase::undetermined) {
                ++sweep.undetermined;
            } else {
                ++sweep.phase_compared;
                if (pt.phase == pt.predicted) ++sweep.phase_agree;
            }
        }
        if (f > 0 && pt.Gamma > config.analysis.fit_gamma_min) {
            fit_u.push_back(pt.u);
            fit_mu.push_back(pt.mu.value);
            fit_err.push_back(pt.mu.std_error);
        }
    }
    sweep.fit = fit_inverse_velocity(fit_u, fit_mu, fit_err);
    for (const PointSummary& pt : sweep.points) sweep.bistable += pt.bistable ? 1 : 0;
    sweep.boundaries = find_boundaries(config, sweep.points);
    return sweep;
}

}  // namespace vibroshear
