// The sweep summary on hand-built outcomes: one pressure with its reference job,
// two vibrated jobs (one drifting), one failed job, and a job whose pressure has no
// reference.
#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <ostream>
#include <numbers>
#include <string>
#include <vector>

#include "sweep/stats/summary.hpp"

#include "near.hpp"

using namespace vibroshear;
using vibroshear::testing::near;

namespace {


// AR(1) noise of unit innovations, uniforms turned into normals by Box-Muller.
std::vector<double> noise(double phi, std::size_t n, std::uint64_t seed) {
    Xoshiro256StarStar rng(seed);
    std::vector<double> v(n);
    double x = 0;
    for (double& e : v) {
        const double g = std::sqrt(-2 * std::log(1 - rng.uniform())) * std::cos(2 * std::numbers::pi * rng.uniform());
        x = phi * x + g;
        e = x;
    }
    return v;
}

// A finished job with mu(t) = mu_mean + mu_trend t + 0.01 mu_noise_scale noise,
// H(t) = 25 + 0.1 noise, over 100 d/V sampled every 0.05.
JobOutcome job(std::uint64_t id, double p, double f, double A, double mu_mean, double mu_noise_scale,
               double mu_trend = 0.0) {
    JobOutcome o;
    o.spec.id = id;
    o.spec.scene.pressure = p;
    o.spec.scene.frequency = f;
    o.spec.scene.amplitude = A;
    o.spec.scene.seed = 1000 + id;
    o.spec.reference = f == 0;
    o.spec.run.transient = 50;
    o.spec.run.sample_interval = 0.05;
    o.steps = 123456 + static_cast<std::int64_t>(id);
    o.transient_steps = 40000;
    o.dt = 1e-3;
    o.wall_time = 12.5 + static_cast<double>(id);
    o.window = 100;
    const std::size_t n = 2000;
    const auto mu_noise = noise(0.5, n, 10 * id + 1);
    const auto H_noise = noise(0.5, n, 10 * id + 2);
    TimeSeries& s = o.series;
    for (std::size_t i = 0; i < n; ++i) {
        const double t = 0.05 * static_cast<double>(i + 1);
        s.t.push_back(t);
        s.mu.push_back(mu_mean + mu_trend * t + 0.01 * mu_noise_scale * mu_noise[i]);
        s.H.push_back(25.0 + 0.1 * H_noise[i]);
        s.Fz_top.push_back(-p * 207.8 + mu_noise[i]);
        s.Fz_bottom.push_back(p * 207.8 + H_noise[i]);
        s.power.push_back(f > 0 ? 100.0 + H_noise[i] : 0.0);
        s.max_overlap.push_back(0.01 + 0.001 * static_cast<double>(i % 7));
    }
    o.max_overlap = 0.016;
    return o;
}

std::vector<JobOutcome> outcomes() {
    std::vector<JobOutcome> v;
    v.push_back(job(1, 10, 0.0, 0.0, 0.30, 1.0));             // reference of p = 10
    v.push_back(job(2, 10, 0.5, 2.0, 0.05, 0.2));             // Gamma 1.97, u 6.28: weakening
    v.push_back(job(3, 10, 0.05, 2.0, 0.29, 1.0, -0.0002));   // Gamma 0.0197: mu drifts by -0.02
    JobOutcome failed = job(4, 10, 1.0, 2.0, 0.1, 1.0);
    failed.failed = true;
    failed.failure = "overlap 0.12 d exceeds the bound 0.05 d";
    failed.failure_time = 37.5;
    failed.max_overlap = 0.12;
    failed.series = TimeSeries{};
    v.push_back(failed);
    v.push_back(job(5, 20, 0.5, 2.0, 0.06, 0.2));  // no reference job at p = 20
    return v;
}

SweepConfig config() {
    SweepConfig c;
    c.bootstrap.resamples = 200;
    c.run.histogram_bins = 12;
    return c;
}

// Bitwise equality, NaN equal to NaN.
bool same(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

bool same(const Estimate& a, const Estimate& b) {
    return same(a.value, b.value) && same(a.std_error, b.std_error) && same(a.ci_low, b.ci_low) &&
           same(a.ci_high, b.ci_high) && same(a.block_length, b.block_length) && a.samples == b.samples;
}

}  // namespace

TEST_CASE("summarise combines replicas into points: mean, spread, honest error, mu0 and phase") {
    // p = 10: three reference replicas, three vibrated replicas of which one failed.
    std::vector<JobOutcome> v;
    const double ref_mu[] = {0.29, 0.30, 0.32};
    const double vib_mu[] = {0.10, 0.14, 0.0};
    for (int r = 0; r < 3; ++r) {
        v.push_back(job(10 + r, 10, 0.0, 0.0, ref_mu[r], 0.2));
        v.back().spec.replica = r;
    }
    for (int r = 0; r < 3; ++r) {
        v.push_back(job(20 + r, 10, 0.5, 2.0, vib_mu[r], 0.2));
        v.back().spec.replica = r;
    }
    v[5].failed = true;
    v[5].failure = "non-finite positions";
    v[5].max_overlap = 0.4;
    v[5].series = TimeSeries{};
    // given out of replica order: the point still lists its replicas in order
    std::swap(v[0], v[1]);
    const SweepSummary s = summarise(config(), v);
    REQUIRE(s.points.size() == 2);
    const PointSummary &ref = s.points[0], &vib = s.points[1];
    CHECK(ref.jobs == std::vector<std::size_t>{1, 0, 2});
    CHECK(ref.spec.replica == 0);
    CHECK(vib.jobs == std::vector<std::size_t>{3, 4, 5});
    CHECK(ref.n_replicas == 3);
    CHECK(ref.n_finished == 3);
    CHECK(vib.n_finished == 2);
    CHECK(vib.n_failed == 1);
    CHECK(vib.max_overlap == 0.4);
    CHECK(vib.status == JobStatus::ok);
    CHECK(vib.steps == s.jobs[3].steps + s.jobs[4].steps + s.jobs[5].steps);

    // the mean of the replicas, their spread, and the error from the spread (it is larger
    // than the within-run errors here) with Student's t for the interval
    double m = 0;
    for (const std::size_t row : ref.jobs) m += s.jobs[row].mu.value / 3;
    CHECK(ref.mu.value == near(m, 1e-15));
    CHECK(ref.mu.spread == near(0.01528, 0.01));
    CHECK(ref.mu.spread > ref.mu.within_error * std::sqrt(3.0));
    CHECK(ref.mu.std_error == near(ref.mu.spread / std::sqrt(3.0), 1e-12));
    CHECK(ref.mu.ci_high - ref.mu.value == near(4.302653 * ref.mu.std_error, 1e-6));  // t(0.975, 2)
    CHECK(vib.mu.ci_high - vib.mu.value == near(12.706205 * vib.mu.std_error, 1e-6));  // t(0.975, 1)

    // mu0 of every vibrated replica and of the point is the reference point's
    for (const std::size_t row : vib.jobs) {
        if (s.jobs[row].status == JobStatus::failed) continue;
        CHECK(same(s.jobs[row].mu0, ref.mu.value));
        CHECK(same(s.jobs[row].mu0_err, ref.mu.std_error));
    }
    CHECK(same(vib.mu0, ref.mu.value));
    CHECK(vib.mu_ratio.value == near(vib.mu.value / ref.mu.value, 1e-12));
    // mu = 0.12 +- 0.02 (t = 12.7: interval down to -0.13) straddles 0.01: undetermined,
    // while each replica alone (errors of 0.001) is clearly weakening
    CHECK(vib.phase == Phase::undetermined);
    CHECK(s.jobs[3].phase == Phase::weakening);
    CHECK(s.jobs[4].phase == Phase::weakening);
    CHECK(s.jobs[5].phase == Phase::none);
    CHECK(ref.phase == Phase::no_weakening);
    CHECK(s.jobs[0].point == 0);
    CHECK(s.jobs[5].point == 1);
}

TEST_CASE("summarise attaches mu0, ratios, penalties and phases, and counts jobs") {
    const SweepConfig cfg = config();
    const SweepSummary s = summarise(cfg, outcomes());
    REQUIRE(s.jobs.size() == 5);
    const JobSummary &ref = s.jobs[0], &weak = s.jobs[1], &drift = s.jobs[2], &bad = s.jobs[3], &lone = s.jobs[4];

    // reference: its own mu is mu0, the ratio is identically 1, eps = mu/mu0 - 1 = 0
    CHECK(ref.status == JobStatus::ok);
    CHECK(ref.mu.value == near(0.30, 0.01));
    CHECK(ref.mu0 == ref.mu.value);
    CHECK(ref.mu0_err == ref.mu.std_error);
    CHECK(ref.mu_ratio.value == 1.0);
    CHECK(ref.energy_penalty == 0.0);
    CHECK(ref.phase == Phase::no_weakening);
    CHECK(ref.u == 0.0);
    CHECK(ref.Gamma == 0.0);
    // AR(0.5) noise: the block bootstrap error exceeds the naive one (about sqrt(3) times)
    CHECK(ref.mu.std_error > 1.3 * ref.mu.naive_error);

    // vibrated, weakened: mu0 from the reference, u = 2 pi, Gamma = 2 pi^2 / 10
    CHECK(weak.status == JobStatus::ok);
    CHECK(weak.mu0 == ref.mu.value);
    CHECK(weak.mu0_err == ref.mu.std_error);
    CHECK(weak.mu_ratio.value == near(weak.mu.value / ref.mu.value, 1e-9));
    CHECK(weak.u == near(6.283185307, 1e-9));
    CHECK(weak.Gamma == near(1.973920880, 1e-9));
    CHECK(weak.energy_penalty ==
          near(energy_penalty(weak.mu.value, ref.mu.value, 10, 0.5, 2, 1.0), 1e-9));
    CHECK(weak.phase == Phase::weakening);
    CHECK(weak.predicted == Phase::weakening);
    // area = 20 * 12 * sqrt(3)/2 = 207.8460969; shear power mu p V area; estimate 40 area
    CHECK(weak.shear_power == near(weak.mu.value * 10 * 207.8460969, 1e-9));
    CHECK(weak.vibration_power_estimate == near(8313.843876, 1e-9));
    CHECK(weak.vibration_power == near(100.0, 0.01));
    CHECK(weak.Fz_top == near(-2078.0, 0.001));
    CHECK(weak.max_overlap == near(0.016, 1e-9));
    CHECK(weak.window == 100.0);
    CHECK(weak.transient == 50.0);
    CHECK(weak.steps == 123458);
    CHECK(weak.dt == 1e-3);
    CHECK(weak.wall_time == 14.5);
    std::int64_t total = 0;
    for (auto c : weak.hist_counts) total += c;
    CHECK(weak.hist_counts.size() == 12);
    CHECK(total == 2000);
    CHECK(weak.hist_lo < 25.0);
    CHECK(weak.hist_hi > 25.0);
    CHECK(weak.sigma_H_over_H.value == near(0.1 * std::sqrt(1 / 0.75) / 25, 0.1));
    CHECK(weak.mser_transient ==
          static_cast<double>(std::max(weak.drift_mu.mser_cut, weak.drift_H.mser_cut)) * 0.05);
    CHECK(weak.drift_mu.mser_cut % 5 == 0);

    // drifting: flagged with the size of the change, still classified and counted
    CHECK(drift.status == JobStatus::drifting);
    CHECK(drift.drift_mu.drifting);
    CHECK_FALSE(drift.drift_H.drifting);
    CHECK(drift.drift_mu.change == near(-0.02, 0.2));
    CHECK(drift.status_reason.rfind("mu drifts by -0.0", 0) == 0);
    CHECK(drift.status_reason.find("over the window (") != std::string::npos);
    // its honest error adds the trend's spread: sqrt(se^2 + change^2 / 12) = about 0.006
    CHECK(drift.mu_run.std_error ==
          near(std::sqrt(drift.mu.std_error * drift.mu.std_error +
                         drift.drift_mu.change * drift.drift_mu.change / 12),
               1e-12));
    CHECK(drift.mu_run.std_error > 2 * drift.mu.std_error);
    CHECK(weak.mu_run.std_error == weak.mu.std_error);  // steady: unchanged
    // r = 0.93 with sigma_r = 0.02 straddles 0.9
    CHECK(drift.phase == Phase::undetermined);
    CHECK(drift.predicted == Phase::no_weakening);

    // failed: reason kept, statistics NaN, parameters and bookkeeping kept
    CHECK(bad.status == JobStatus::failed);
    CHECK(bad.status_reason == "overlap 0.12 d exceeds the bound 0.05 d");
    CHECK(std::isnan(bad.mu.value));
    CHECK(std::isnan(bad.mu.std_error));
    CHECK(std::isnan(bad.H.value));
    CHECK(std::isnan(bad.sigma_H_over_H.value));
    CHECK(std::isnan(bad.mu_ratio.value));
    CHECK(std::isnan(bad.energy_penalty));
    CHECK(std::isnan(bad.Fz_top));
    CHECK(bad.hist_counts.empty());
    CHECK(bad.max_overlap == 0.12);
    CHECK(bad.steps == 123460);
    CHECK(bad.Gamma == near(4 * std::numbers::pi * std::numbers::pi * 2 / 10, 1e-9));

    CHECK(bad.phase == Phase::none);

    // no reference at p = 20: no mu0, only superlubric can be told
    CHECK(lone.status == JobStatus::ok);
    CHECK(std::isnan(lone.mu0));
    CHECK(std::isnan(lone.mu_ratio.value));
    CHECK(std::isnan(lone.energy_penalty));
    CHECK(lone.phase == Phase::undetermined);

    CHECK(s.finished == 4);
    CHECK(s.drifting == 1);
    CHECK(s.failed == 1);
    CHECK(s.phase_compared == 1);  // point of job 2
    CHECK(s.phase_agree == 1);
    CHECK(s.undetermined == 2);    // points of jobs 3 and 5
    // one replica each: the points are the jobs
    REQUIRE(s.points.size() == 5);
    for (std::size_t i = 0; i < 5; ++i) {
        CHECK(s.jobs[i].point == i);
        CHECK(s.points[i].jobs == std::vector<std::size_t>{i});
        CHECK(same(s.points[i].mu.value, s.jobs[i].mu_run.value));
        CHECK(same(s.points[i].mu.std_error, s.jobs[i].mu_run.std_error));
        CHECK(same(s.points[i].mu.ci_high, s.jobs[i].mu_run.ci_high));
        CHECK(s.points[i].phase == s.jobs[i].phase);
    }
    CHECK(s.points[3].status == JobStatus::failed);
    CHECK(s.points[3].n_failed == 1);
    CHECK(s.points[3].max_overlap == 0.12);
    // fit over Gamma > 0.2: job 2 (Gamma 1.97) and job 5 (Gamma 0.99)
    CHECK(s.fit.points == 2);
    const double c2 = weak.mu.value * weak.u, c5 = lone.mu.value * lone.u;
    CHECK(s.fit.c > std::min(c2, c5));
    CHECK(s.fit.c < std::max(c2, c5));
}

namespace {
// Two summaries of one job the same, bit for bit: its statistics and what the points gave it.
void check_same_job(const JobSummary& x, const JobSummary& y) {
    CHECK(same(x.mu, y.mu));
    CHECK(same(x.H, y.H));
    CHECK(same(x.sigma_H_over_H, y.sigma_H_over_H));
    CHECK(same(x.mu0, y.mu0));
    CHECK(same(x.mu_ratio.error, y.mu_ratio.error));
    CHECK(same(x.energy_penalty, y.energy_penalty));
    CHECK(same(x.mser_transient, y.mser_transient));
    CHECK(x.hist_counts == y.hist_counts);
    CHECK(x.status == y.status);
    CHECK(x.status_reason == y.status_reason);
    CHECK(x.phase == y.phase);
}
}  // namespace

TEST_CASE("summarise is a deterministic function of config and outcomes, seeded per job and stream") {
    const SweepConfig cfg = config();
    const auto in = outcomes();
    const SweepSummary a = summarise(cfg, in);
    const SweepSummary b = summarise(cfg, in);
    REQUIRE(a.jobs.size() == b.jobs.size());
    for (std::size_t i = 0; i < a.jobs.size(); ++i) {
        CAPTURE(i);
        check_same_job(a.jobs[i], b.jobs[i]);
    }
    CHECK(same(a.fit.c, b.fit.c));
    CHECK(same(a.fit.c_err, b.fit.c_err));

    // The job's seed drives its bootstrap: another seed, other replicates (the reference,
    // f = 0, is bootstrapped; a vibrated job's whole-period batches use no random numbers).
    auto reseeded = in;
    reseeded[0].spec.scene.seed += 1;
    reseeded[1].spec.scene.seed += 1;
    const SweepSummary c = summarise(cfg, reseeded);
    CHECK(c.jobs[0].mu.value == a.jobs[0].mu.value);
    CHECK(c.jobs[0].mu.std_error != a.jobs[0].mu.std_error);
    REQUIRE(a.jobs[1].mu.batches > 0);
    CHECK(same(c.jobs[1].mu, a.jobs[1].mu));
    CHECK(same(c.jobs[2].mu, a.jobs[2].mu));  // other jobs untouched

    // mu and H use different streams: the same series gives different replicates.
    auto twin = in;
    twin[0].series.H = twin[0].series.mu;
    const SweepSummary d = summarise(cfg, twin);
    CHECK(d.jobs[0].H.value == d.jobs[0].mu.value);
    CHECK(d.jobs[0].H.std_error != d.jobs[0].mu.std_error);
}

TEST_CASE("summarise with a job-statistics cache: the summary of the same jobs, each job measured once") {
    const SweepConfig cfg = config();
    const auto in = outcomes();
    REQUIRE(in.size() >= 3);
    const SweepSummary plain = summarise(cfg, in);
    // A rebuild as the sweep's writer does it: first with some jobs finished, then all.
    JobSummaryCache cache;
    const std::vector<JobOutcome> first(in.begin(), in.begin() + 2);
    (void)summarise(cfg, first, &cache);
    CHECK(cache.size() == 2);
    const SweepSummary cached = summarise(cfg, in, &cache);
    CHECK(cache.size() == in.size());
    REQUIRE(cached.jobs.size() == plain.jobs.size());
    for (std::size_t i = 0; i < plain.jobs.size(); ++i) {
        CAPTURE(i);
        check_same_job(plain.jobs[i], cached.jobs[i]);  // mu0 and the phase set from the points, cached or not
    }
    REQUIRE(cached.points.size() == plain.points.size());
    for (std::size_t k = 0; k < plain.points.size(); ++k) {
        CAPTURE(k);
        CHECK(same(plain.points[k].mu.value, cached.points[k].mu.value));
        CHECK(same(plain.points[k].mu.std_error, cached.points[k].mu.std_error));
        CHECK(plain.points[k].phase == cached.points[k].phase);
    }
    CHECK(same(plain.fit.c, cached.fit.c));
    // A cached job is taken as it was measured: its statistics are not computed again.
    JobSummaryCache marked = cache;
    marked.at(in[0].spec.id).mu.value = 12345.0;
    CHECK(summarise(cfg, in, &marked).jobs[0].mu.value == 12345.0);
}

TEST_CASE("summarise: a constant H gets a unit-wide histogram - inconsistent series are rejected") {
    SweepConfig cfg = config();
    auto in = outcomes();
    for (double& h : in[1].series.H) h = 24.0;
    const SweepSummary s = summarise(cfg, in);
    CHECK(s.jobs[1].hist_lo == 23.5);
    CHECK(s.jobs[1].hist_hi == 24.5);
    CHECK(s.jobs[1].sigma_H_over_H.value == 0.0);

    auto short_job = outcomes();
    short_job[2].series.mu.pop_back();
    CHECK_THROWS_AS(summarise(cfg, short_job), std::invalid_argument);

    auto empty = outcomes();
    empty[1].series = TimeSeries{};
    const SweepSummary e = summarise(cfg, empty);
    CHECK(e.jobs[1].status == JobStatus::failed);
    CHECK(e.jobs[1].status_reason.find("0 samples") != std::string::npos);
    CHECK(e.failed == 2);
}
