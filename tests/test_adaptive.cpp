// Adaptive replicas and boundary refinement (sweep/plan/adaptive.hpp) on synthetic outcomes: a
// model of mu(u) stands in for the simulations, so that whole adaptive sweeps are planned
// in milliseconds. Also the keys that ask for them, and the bistable points.
#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <numbers>
#include <set>
#include <string>
#include <vector>

#include "sweep/plan/adaptive.hpp"
#include "sweep/stats/analysis.hpp"
#include "sweep/config/config.hpp"
#include "sweep/plan/grid.hpp"
#include "sweep/stats/summary.hpp"

#include "config_helpers.hpp"

using namespace vibroshear;
using json = nlohmann::json;

namespace {

json base() {
    return json::parse(R"({
        "scene": {"particles": 150, "wall_cells": [6, 6], "stiffness": 1e3},
        "run": {"transient": 2, "production": 4, "replicas": {"min": 2, "max": 6}, "reference_replicas": 4},
        "grid": {"pressure": [1, 10], "frequency": [0.02, 0.2, 2], "amplitude": [0.5, 2],
                 "refine": {"boundaries": ["weakening", "superlubric"], "ratio": 1.3, "max_points": 10}},
        "bootstrap": {"resamples": 100}
    })");
}

using vibroshear::testing::error_of;

// base() with the value at a JSON pointer replaced.
json with(const char* pointer, json value) { return vibroshear::testing::with_value(base(), pointer, value); }

// A model of the layer: mu0 = 0.25; weakened to 0.1/u above u = 0.4 (capped at mu0);
// the replicas scatter by `scatter` (relative) around it, more near the weakening onset
// at u = 0.4 where a lone run could not decide; H = 20 (or `dilated` on odd replicas
// where u lies in [dilated_lo, dilated_hi]).
// With plateau_hi > 0, mu sits at the superlubric threshold 0.01 for u in [plateau_lo,
// plateau_hi]: a gradual transition no count of replicas decides.
struct Model {
    double scatter = 0.02;
    double dilated_lo = 0, dilated_hi = 0, dilated = 60;
    double plateau_lo = 0, plateau_hi = 0;
    double mu(double u) const {
        if (plateau_hi > 0 && u >= plateau_lo && u <= plateau_hi) return 0.01;
        return u < 0.4 ? 0.25 : std::min(0.25, 0.1 / u);
    }
};

JobOutcome outcome(const JobSpec& spec, const Model& model) {
    JobOutcome o;
    o.spec = spec;
    o.window = 50;
    o.dt = 1e-3;
    o.steps = 1000;
    o.production_stop = "window";
    const double u = velocity_amplitude(spec.scene.frequency, spec.scene.amplitude);
    Xoshiro256StarStar rng(spec.scene.seed);
    // A run's offset: the slow modes one window does not average out.
    const double near_onset = std::abs(std::log(std::max(u, 1e-9) / 0.4)) < 0.3 ? 4.0 : 1.0;
    const double offset = model.scatter * near_onset * (rng.uniform() - 0.5) * 3.4;
    const bool dilated = spec.replica % 2 == 1 && u >= model.dilated_lo && u <= model.dilated_hi;
    const double m = model.mu(spec.reference ? 0.0 : u) * (1 + offset);
    for (int i = 0; i < 1000; ++i) {
        o.series.t.push_back(0.05 * (i + 1));
        o.series.mu.push_back(m + 0.002 * (rng.uniform() - 0.5));
        o.series.H.push_back((dilated ? model.dilated : 20.0) + 0.05 * (rng.uniform() - 0.5));
        o.series.Fz_top.push_back(0);
        o.series.Fz_bottom.push_back(0);
        o.series.power.push_back(0);
        o.series.max_overlap.push_back(0.01);
    }
    o.max_overlap = 0.01;
    return o;
}

// Plans and "runs" (the model) until the plan is complete: the finished outcomes, the
// plan, and how many times the planner was asked.
struct Swept {
    std::map<std::uint64_t, JobOutcome> finished;
    SweepPlan plan;
    int waves = 0;
};
Swept sweep(const SweepConfig& config, const Model& model, const std::set<double>& only_pressures = {}) {
    Swept s;
    for (;;) {
        s.plan = plan_sweep(config, s.finished);
        bool ran = false;
        for (const JobSpec& j : s.plan.jobs) {
            if (!only_pressures.empty() && !only_pressures.count(j.scene.pressure)) continue;
            if (s.finished.count(j.id)) continue;
            s.finished.emplace(j.id, outcome(j, model));
            ran = true;
        }
        if (!ran) break;
        REQUIRE(++s.waves < 100);
    }
    return s;
}

SweepSummary summary_of(const SweepConfig& config, const Swept& s) {
    std::vector<JobOutcome> outcomes;
    for (const JobSpec& j : s.plan.jobs)
        if (s.finished.count(j.id)) outcomes.push_back(s.finished.at(j.id));
    return summarise(config, outcomes);
}

}  // namespace

TEST_CASE("run.replicas {min, max}, grid.refine, grid.gamma_min and run.start: parsed, resolved, refused by name") {
    const SweepConfig c = parse_config(base());
    CHECK(c.replicas == 2);
    CHECK(c.replicas_max == 6);
    CHECK(c.reference_replicas == 4);
    CHECK(c.adaptive());
    REQUIRE(c.refine.boundaries.size() == 2);
    CHECK(c.refine.boundaries[0] == Boundary::weakening);
    CHECK(c.refine.ratio == 1.3);
    CHECK(c.refine.max_points == 10);
    // The resolved config gives the same config back.
    const SweepConfig again = parse_config(c.resolved);
    CHECK(again.resolved == c.resolved);
    CHECK(again.replicas_max == 6);
    // A plain config resolves without the new keys (an earlier sweep's journal still resumes).
    json plain = base();
    plain["run"].erase("replicas");
    plain["grid"].erase("refine");
    const SweepConfig p = parse_config(plain);
    CHECK_FALSE(p.adaptive());
    CHECK_FALSE(p.resolved["grid"].contains("refine"));
    CHECK_FALSE(p.resolved["run"].contains("start"));
    CHECK(p.resolved["run"]["replicas"] == 1);

    CHECK(error_of(with("/run/replicas", json{{"min", 1}, {"max", 4}})) == "run.replicas.min: 1 must be >= 2");
    CHECK(error_of(with("/run/replicas", json{{"min", 3}, {"max", 2}})) ==
          "run.replicas.max: 2 is fewer than run.replicas.min (3)");
    CHECK(error_of(with("/run/replicas", json{{"min", 3}})).find("needs both \"min\" and \"max\"") != std::string::npos);
    CHECK(error_of(with("/run/replicas", json{{"min", 2}, {"max", 4}, {"mx", 5}})).find("did you mean \"max\"") !=
          std::string::npos);
    CHECK(error_of(with("/grid/refine/boundaries", json{"weakening", "lubric"})) ==
          "grid.refine.boundaries[1]: \"lubric\" is not a boundary: use \"weakening\" or \"superlubric\"");
    CHECK(error_of(with("/grid/refine/boundaries", json{"weakening", "weakening"})) ==
          "grid.refine.boundaries[1]: \"weakening\" is named twice");
    CHECK(error_of(with("/grid/refine/ratio", 1.0)) == "grid.refine.ratio: 1 is outside (1, 10]");
    CHECK(error_of(with("/grid/refine/max_points", 0)) == "grid.refine.max_points: 0 must be >= 1");
    CHECK(error_of(with("/grid/gamma_min", -1)) == "grid.gamma_min: -1 must be >= 0 (0: every point runs)");
    CHECK(error_of(with("/run/start", "hot")).find("run.start: \"hot\" is not a start") == 0);
    CHECK(parse_config(with("/run/start", "dilated")).run.start == StartKind::dilated);
    CHECK(parse_config(with("/run/start", "kicked")).run.start == StartKind::kicked);
    CHECK(error_of(with("/run/start", 1)).find("run.start: 1 is") == 0);
}

TEST_CASE("run.start dilated, grid.gamma_min and grid.u_max: a dilated job is another job, points outside are not planned") {
    json j = base();
    const auto dense = expand_grid(parse_config(j));
    j["run"]["start"] = "dilated";
    const auto dilated = expand_grid(parse_config(j));
    REQUIRE(dense.size() == dilated.size());
    for (std::size_t k = 0; k < dense.size(); ++k) CHECK(dense[k].id != dilated[k].id);
    CHECK(job_canonical_text(dilated[0].scene, dilated[0].run, 1).find("run.start=1") != std::string::npos);
    CHECK(job_canonical_text(dense[0].scene, dense[0].run, 1).find("run.start") == std::string::npos);

    j = base();
    j["grid"]["gamma_min"] = 0.05;
    const auto kept = expand_grid(parse_config(j));
    for (const JobSpec& job : kept)
        if (!job.reference) CHECK(vibration_intensity(job.scene.pressure, job.scene.frequency, job.scene.amplitude) >= 0.05);
    CHECK(kept.size() < dense.size());

    j = base();
    j["grid"]["u_max"] = 3.0;
    for (const JobSpec& job : expand_grid(parse_config(j)))
        if (!job.reference) CHECK(velocity_amplitude(job.scene.frequency, job.scene.amplitude) <= 3.0);
    CHECK(error_of(with("/grid/u_max", -2)) == "grid.u_max: -2 must be >= 0 (0: every point runs)");
}

TEST_CASE("adaptive replicas: more only where the phase is undetermined, in batches of min, up to max") {
    json j = base();
    j["grid"].erase("refine");
    j["grid"]["frequency"] = json::array({0.02, 0.035, 0.2, 2});  // u = 0.44 at A = 2: near the onset
    const SweepConfig config = parse_config(j);
    const Swept s = sweep(config, Model{});
    CHECK(s.plan.complete);
    const SweepSummary summary = summary_of(config, s);
    int grown = 0;
    for (const PointSummary& pt : summary.points) {
        CAPTURE(pt.spec.scene.pressure);
        CAPTURE(pt.spec.scene.frequency);
        CAPTURE(pt.spec.scene.amplitude);
        if (pt.spec.reference) {
            CHECK(pt.n_replicas == 4);
            continue;
        }
        CHECK(pt.n_replicas >= 2);
        CHECK(pt.n_replicas <= 6);
        CHECK(pt.n_replicas % 2 == 0);  // batches of run.replicas.min
        // A point stops at its cap or once decided; one below the cap is decided.
        if (pt.n_replicas < 6) CHECK(pt.decided);
        if (!pt.decided) CHECK(pt.n_replicas == 6);
        grown += pt.n_replicas > 2 ? 1 : 0;
    }
    CHECK(grown > 0);  // the model's points near the onset needed more than the minimum
    // Replica indices run 0 .. n - 1 at every point.
    for (const PointSummary& pt : summary.points)
        for (std::size_t k = 0; k < pt.jobs.size(); ++k) CHECK(summary.jobs[pt.jobs[k]].spec.replica == static_cast<int>(k));
}

TEST_CASE("refinement: each boundary at each (p, A) bracketed within the ratio, a zone, capped, or none in range") {
    const SweepConfig config = parse_config(base());
    const Swept s = sweep(config, Model{});
    CHECK(s.plan.complete);
    CHECK(s.plan.rounds > 1);
    const SweepSummary summary = summary_of(config, s);
    REQUIRE(summary.boundaries.size() == 2 * 2 * 2);  // (p, A) x 2 boundaries
    int bracketed = 0;  // bracketed or zone: either holds the model's boundary
    for (const BoundaryRow& b : summary.boundaries) {
        CAPTURE(b.spec.scene.pressure);
        CAPTURE(b.spec.scene.amplitude);
        CAPTURE(boundary_name(b.boundary));
        CAPTURE(b.status);
        CHECK((b.status == "bracketed" || b.status == "zone" || b.status == "capped" || b.status == "none"));
        CHECK(b.refined <= config.refine.max_points);
        if (b.status == "bracketed" || b.status == "zone") {
            ++bracketed;
            if (b.status == "bracketed") CHECK(b.u_high / b.u_low <= 1.3);
            // The model's boundaries: weakening where 0.1/u = 0.9 mu0, superlubric at u = 10.
            const double u_true = b.boundary == Boundary::weakening ? 0.1 / (0.9 * 0.25) : 10.0;
            // Within the model's run-to-run scatter near the onset (+-14 % in mu, hence in u).
            CHECK(b.u_low <= u_true * 1.15);
            CHECK(b.u_high >= u_true / 1.15);
            CHECK(b.transitions == 1);
        }
        if (b.status == "none") CHECK((std::isnan(b.u_low) != std::isnan(b.u_high)));
    }
    CHECK(bracketed >= 4);
    // Refined points are marked and lie between grid frequencies.
    int refined = 0;
    for (const PointSummary& pt : summary.points) refined += pt.refined ? 1 : 0;
    CHECK(refined > 0);
}

TEST_CASE("refinement stops at an undetermined zone: a gradual transition sampled within the ratio is a result") {
    const SweepConfig config = parse_config(with("/grid/refine/ratio", 1.5));
    Model model;
    model.plateau_lo = 5;
    model.plateau_hi = 15;
    const Swept s = sweep(config, model);
    CHECK(s.plan.complete);
    const SweepSummary summary = summary_of(config, s);
    int zones = 0;
    for (const BoundaryRow& b : summary.boundaries) {
        CAPTURE(b.spec.scene.pressure);
        CAPTURE(b.spec.scene.amplitude);
        CAPTURE(boundary_name(b.boundary));
        CAPTURE(b.status);
        CHECK(b.status != "open");
        if (b.status != "zone") continue;
        CHECK(b.u_high > 1.5 * b.u_low);
        // The undetermined points lie where the model leaves the phase open: on the plateau
        // (superlubric), or where the replicas scatter most, around the weakening onset
        // at u = 0.44 (weakening).
        const double open_lo = b.boundary == Boundary::superlubric ? model.plateau_lo : 0.25;
        const double open_hi = b.boundary == Boundary::superlubric ? model.plateau_hi : 0.7;
        zones += b.boundary == Boundary::superlubric ? 1 : 0;
        // Stopped by the zone, not by the cap.
        CHECK(b.refined < config.refine.max_points);
        const auto lo = std::find(b.group.begin(), b.group.end(), b.low);
        const auto hi = std::find(b.group.begin(), b.group.end(), b.high);
        REQUIRE(hi - lo >= 2);
        for (auto it = lo; it < hi; ++it) CHECK(summary.points[*(it + 1)].u <= 1.5 * summary.points[*it].u * (1 + 1e-9));
        for (auto it = lo + 1; it < hi; ++it) {
            CHECK(summary.points[*it].u >= open_lo);
            CHECK(summary.points[*it].u <= open_hi);
            CHECK_FALSE(summary.points[*it].decided);
            CHECK(summary.points[*it].n_replicas == config.replicas_max);
        }
    }
    // A/d = 2 crosses the plateau at both pressures (u from 2.5 to 25 on the grid).
    CHECK(zones >= 2);
}

TEST_CASE("the plan is a function of finished outcomes: group by group, whatever else has run") {
    const SweepConfig config = parse_config(base());
    const Swept all = sweep(config, Model{});
    // Only p = 10's jobs run: its plan is the same as in the whole sweep (a shard owning it).
    const Swept one = sweep(config, Model{}, {10.0});
    std::vector<std::uint64_t> a, b;
    for (const JobSpec& j : all.plan.jobs)
        if (j.scene.pressure == 10) a.push_back(j.id);
    for (const JobSpec& j : one.plan.jobs)
        if (j.scene.pressure == 10) b.push_back(j.id);
    CHECK(a == b);
    CHECK_FALSE(one.plan.complete);  // p = 1 never ran
    // Planning again from the same outcomes gives the same jobs in the same order.
    const SweepPlan again = plan_sweep(config, all.finished);
    REQUIRE(again.jobs.size() == all.plan.jobs.size());
    for (std::size_t k = 0; k < again.jobs.size(); ++k) CHECK(again.jobs[k].id == all.plan.jobs[k].id);
    // Every planned job has the identity and seed its parameters give.
    for (const JobSpec& j : all.plan.jobs) {
        CHECK(j.id == job_identity(j.scene, j.run, config.seed, j.replica));
        CHECK(j.scene.seed == job_seed(config.seed, j.id));
    }
}

TEST_CASE("bistable: replicas on two branches are a result - decided, marked, and no more replicas") {
    json j = base();
    j["grid"].erase("refine");
    j["grid"]["frequency"] = json::array({0.5});
    j["grid"]["amplitude"] = json::array({2});
    j["grid"]["pressure"] = json::array({1});
    const SweepConfig config = parse_config(j);
    Model model;
    model.dilated_lo = 1, model.dilated_hi = 100;  // the odd replicas dilated (H 60 against 20)
    const Swept s = sweep(config, model);
    const SweepSummary summary = summary_of(config, s);
    const PointSummary* pt = nullptr;
    for (const PointSummary& p : summary.points)
        if (!p.spec.reference) pt = &p;
    REQUIRE(pt != nullptr);
    CHECK(pt->bistable);
    CHECK(pt->decided);
    CHECK(pt->n_replicas == 2);
    CHECK(pt->n_dilated == 1);
    CHECK(pt->H_dense == doctest::Approx(20).epsilon(0.01));
    CHECK(pt->H_dilated == doctest::Approx(60).epsilon(0.01));
    for (const std::size_t row : pt->jobs) CHECK(summary.jobs[row].branch == summary.jobs[row].spec.replica % 2);
    CHECK(summary.bistable == 1);
    // The reference (H 20 in every replica) is not bistable; nor are replicas 20 and 21 apart.
    for (const PointSummary& p : summary.points)
        if (p.spec.reference) CHECK_FALSE(p.bistable);
    model.dilated = 21;
    const SweepSummary near = summary_of(config, sweep(config, model));
    for (const PointSummary& p : near.points) CHECK_FALSE(p.bistable);
}

TEST_CASE("overlap_exceeded: a job past scene.max_overlap is flagged, and its point") {
    json j = base();
    j["run"]["replicas"] = 2;
    j["grid"].erase("refine");
    j["grid"]["pressure"] = json::array({1});
    const SweepConfig config = parse_config(j);
    std::vector<JobOutcome> outcomes;
    for (const JobSpec& job : expand_grid(config)) {
        JobOutcome o = outcome(job, Model{});
        if (job.scene.frequency == 2 && job.scene.amplitude == 2 && job.replica == 1) o.max_overlap = 0.0501;
        outcomes.push_back(o);
    }
    const SweepSummary summary = summarise(config, outcomes);
    int flagged_jobs = 0, flagged_points = 0;
    for (const JobSummary& js : summary.jobs) flagged_jobs += js.overlap_exceeded ? 1 : 0;
    for (const PointSummary& pt : summary.points) {
        flagged_points += pt.overlap_exceeded ? 1 : 0;
        if (pt.overlap_exceeded) CHECK(pt.spec.scene.frequency == 2);
    }
    CHECK(flagged_jobs == 1);
    CHECK(flagged_points == 1);
}
