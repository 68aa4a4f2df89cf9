// Single jobs at the grid's hard corners (the plane at 2 pi f A = 126 V): overlaps at the
// study's stiffness and with auto stiffness, a job too soft for its vibration stopped
// with the reason; auto stiffness's k_n; the production window in whole periods.
#include <doctest/doctest.h>

#include <cmath>
#include <numbers>
#include <utility>

#include "sweep/plan/grid.hpp"
#include "sweep/run/job_runner.hpp"

#include "cli_helpers.hpp"
#include "sweep_helpers.hpp"

namespace fs = std::filesystem;
using namespace vibroshear;

using namespace vibroshear::testing;
using namespace vibroshear::testing::sweep_tests;

namespace {

JobSpec corner_job(double p, double f, double A, double e) {
    JobSpec job;
    job.scene.particles = 300;
    job.scene.wall_nx = 8;
    job.scene.wall_ny = 6;
    job.scene.pressure = p;
    job.scene.frequency = f;
    job.scene.amplitude = A;
    job.scene.restitution = e;
    job.run.transient = 1.0;
    job.run.production = 1.0;
    job.run.checkpoint_interval = 10.0;
    return job;
}

}  // namespace

TEST_CASE("the hard corners of the grid run without blow-up where k_n = 1e4 p keeps overlaps small") {
    // p = 100 with the strongest vibration of the study's grid (the plane moves at
    // 2 pi f A = 126 V): a head-on impact at 126 V overlaps by 126 sqrt(m_eff / k_n) =
    // 0.09 d. Restitution near 0 and near 1: nearly elastic grains keep the speed of
    // earlier impacts and can meet the plane faster than it moves, so for them only the
    // failure bound (0.3 d) is asked; damped grains stay near a single impact's overlap.
    for (auto [e, bound] : {std::pair{0.9, 0.15}, std::pair{0.05, 0.15}, std::pair{0.999, 0.3}}) {
        CAPTURE(e);
        const auto out = run_job(corner_job(100, 10, 2, e), std::nullopt, {});
        REQUIRE(out);
        CAPTURE(out->failure);
        CHECK(!out->failed);
        CHECK(out->max_overlap < bound);
        for (double mu : out->series.mu) CHECK(std::isfinite(mu));
        for (double H : out->series.H) CHECK(H > 0.0);
    }
}

TEST_CASE("frictional spheres in the hard corner (p = 100, f = 10, A = 2) run without blow-up") {
    for (double mu_p : {0.5, 2.0}) {
        CAPTURE(mu_p);
        JobSpec job = corner_job(100, 10, 2, 0.9);
        job.scene.friction = mu_p;
        const auto out = run_job(job, std::nullopt, {});
        REQUIRE(out);
        CAPTURE(out->failure);
        CHECK(!out->failed);
        CHECK(out->max_overlap < 0.15);
        for (double mu : out->series.mu) CHECK(std::isfinite(mu));
        for (double H : out->series.H) CHECK(H > 0.0);
    }
}

TEST_CASE("where k_n = 1e4 p is too soft for the vibration, the job stops with the reason, not a blow-up") {
    // p = 1, f = 10, A = 2: impacts at 126 V would overlap by 0.9 d at k_n = 1e4.
    const auto out = run_job(corner_job(1, 10, 2, 0.9), std::nullopt, {});
    REQUIRE(out);
    CHECK(out->failed);
    CHECK(out->failure.find("beyond the bound 0.3 d") != std::string::npos);
    CHECK(out->failure_time > 0.0);
    // the overlap that failed it is recorded, not only named in the reason
    CHECK(out->max_overlap > 0.3);
    // and it was predicted: check warns past scene.max_overlap
    CHECK(make_scene(corner_job(1, 10, 2, 0.9).scene).predicted_overlap > 1.0);
}

TEST_CASE("auto stiffness: k_n just large enough for the predicted peak overlap, never below the study's") {
    SceneParams s;
    s.pressure = 1;
    s.frequency = 10;
    s.amplitude = 2;
    s.auto_stiffness = true;
    s.max_overlap = 0.05;
    const double k = stiffness_for_overlap(s);
    CHECK(predicted_peak_overlap(s, k) == doctest::Approx(0.05).epsilon(1e-12));
    CHECK(k > 1e4);
    // (2 + e) v sqrt(m/k) with v = 2 pi 10 2: about 2.8e7
    CHECK(k == doctest::Approx(std::numbers::pi / 6 * std::pow(2.9 * 40 * std::numbers::pi / 0.05, 2)).epsilon(1e-3));
    const Scene scene = make_scene(s);
    CHECK(scene.k_n == k);
    // a job whose k_n the impact rule chose reports calibrated_flow's prediction at it
    SceneParams flow = s;
    flow.overlap_model = OverlapModel::calibrated_flow;
    CHECK(scene.predicted_overlap == predicted_peak_overlap(flow, k));
    SceneParams calibrated = s;
    calibrated.overlap_model = OverlapModel::calibrated;
    CHECK(scene.dt < make_scene(SceneParams{}).dt);
    // the calibrated model with its margin: margin x prediction lands on the bound
    calibrated.overlap_margin = 1.5;
    const double kc = stiffness_for_overlap(calibrated);
    CHECK(1.5 * predicted_peak_overlap(calibrated, kc) == doctest::Approx(0.05).epsilon(1e-12));
    CHECK(make_scene(calibrated).predicted_overlap == doctest::Approx(0.05 / 1.5).epsilon(1e-12));
    // its three sources by hand: chains 173 p / k, impacts at 2.81 u and 5.15 sqrt(p) (Gamma >= 1)
    const double u = 2 * std::numbers::pi * 10 * 2, m = std::numbers::pi / 6;
    CHECK(predicted_peak_overlap(calibrated, kc) ==
          doctest::Approx(std::sqrt(std::pow(173.0 / kc, 2) + m / kc * (std::pow(2.81 * u, 2) + 5.15 * 5.15)))
              .epsilon(1e-12));
    // calibrated_flow with its margin lands on the bound too, and its load term fades past
    // G0: at Gamma = (2 pi 10)^2 2 = 7.9e3 the lift Gamma^q / (1 + (Gamma/G0)^s) is ~0
    flow.overlap_margin = 1.5;
    const double kf = stiffness_for_overlap(flow);
    CHECK(1.5 * predicted_peak_overlap(flow, kf) == doctest::Approx(0.05).epsilon(1e-12));
    CHECK(make_scene(flow).predicted_overlap == doctest::Approx(0.05 / 1.5).epsilon(1e-12));
    {
        using F = OverlapCalibrationFlow;
        const double gamma = 2 * std::pow(2 * std::numbers::pi * 10, 2);
        const double lift = std::pow(gamma, F::lift) / (1 + std::pow(gamma / F::gamma_0, F::fade));
        CHECK(predicted_peak_overlap(flow, kf) ==
              doctest::Approx(std::sqrt(std::pow(F::chain / kf, 2) +
                                        m / kf * (std::pow(F::plane * u, 2) + F::load * F::load * lift)))
                  .epsilon(1e-12));
        // at Gamma = 1 (p = 1, A = 1, f = 1/(2 pi)) the lift is 1 / (1 + G0^-s)
        SceneParams one = flow;
        one.amplitude = 1;
        one.frequency = 1 / (2 * std::numbers::pi);
        const double k1 = 1e5;
        CHECK(predicted_peak_overlap(one, k1) ==
              doctest::Approx(std::sqrt(std::pow(F::chain / k1, 2) +
                                        m / k1 * (std::pow(F::plane, 2) +
                                                  F::load * F::load / (1 + std::pow(1 / F::gamma_0, F::fade)))))
                  .epsilon(1e-12));
    }
    // a gentle vibration and the plane at rest keep the study's k_n = 1e4 p d
    s.frequency = 0.1;
    s.amplitude = 0.1;
    CHECK(stiffness_for_overlap(s) == 1e4);
    s.frequency = 0;
    CHECK(make_scene(s).k_n == 1e4);
    CHECK(predicted_peak_overlap(s, 1e4) == doctest::Approx(std::sqrt(3.0) / 2 / 1e4).epsilon(1e-12));
    CHECK(make_scene(s).predicted_overlap ==
          doctest::Approx(OverlapCalibrationFlow::chain / 1e4).epsilon(1e-12));  // the force chains
    // the identity: auto enters it, off it leaves the identity of the plain job
    SceneParams plain;
    SceneParams with = plain;
    with.max_overlap = 0.07;  // no effect without auto
    CHECK(job_identity(plain, RunParams{}, 1) == job_identity(with, RunParams{}, 1));
    with.auto_stiffness = true;
    CHECK(job_identity(plain, RunParams{}, 1) != job_identity(with, RunParams{}, 1));
}

TEST_CASE("the p = 1 and p = 100 corners (2 pi f A = 126 V) run with auto stiffness, overlaps near the bound") {
    for (const double p : {1.0, 100.0}) {
        CAPTURE(p);
        JobSpec job = corner_job(p, 10, 2, 0.9);
        job.scene.auto_stiffness = true;
        job.run.transient = 0.5;
        job.run.production = 0.5;
        const auto out = run_job(job, std::nullopt, {});
        REQUIRE(out);
        CAPTURE(out->failure);
        CHECK(!out->failed);
        MESSAGE("p = " << p << ": k_n = " << make_scene(job.scene).k_n << ", dt = " << out->dt
                       << ", max overlap " << out->max_overlap << " d (predicted 0.05 d), " << out->steps << " steps");
        CHECK(out->max_overlap < 0.06);
        for (double mu : out->series.mu) CHECK(std::isfinite(mu));
        for (double H : out->series.H) CHECK(H > 0.0);
    }
}

TEST_CASE("the production window spans whole vibration periods") {
    SceneParams p;
    p.frequency = 0.3;
    p.amplitude = 1.0;
    RunParams r;
    r.production = 100.0;
    const Scene s = make_scene(p);
    const JobPlan plan = plan_job(s, r);
    // 30 periods of 1/0.3: within half a sample interval
    CHECK(std::abs(plan.window - 30 / 0.3) <= 0.5 * plan.steps_per_sample * plan.dt + 1e-12);
    CHECK(plan.samples == std::llround(plan.window / (plan.steps_per_sample * plan.dt)));
}
