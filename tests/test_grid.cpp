// Grid expansion: counts, order, merging, identities and seeds.
#include <doctest/doctest.h>

#include <cmath>
#include <functional>
#include <set>
#include <string>
#include <tuple>
#include <vector>

#include "sweep/config/config.hpp"
#include "sweep/plan/grid.hpp"
#include "engine/random.hpp"

using vibroshear::JobSpec;
using vibroshear::RunParams;
using vibroshear::SceneParams;
using vibroshear::SweepConfig;

namespace {

vibroshear::Axis list(std::vector<double> values) {
    vibroshear::Axis a;
    a.values = std::move(values);
    return a;
}

SweepConfig grid(std::vector<double> p, std::vector<double> f, std::vector<double> a) {
    SweepConfig c;
    c.pressure = list(std::move(p));
    c.frequency = list(std::move(f));
    c.amplitude = list(std::move(a));
    return c;
}

std::vector<std::tuple<double, double, double, bool>> points(const std::vector<JobSpec>& jobs) {
    std::vector<std::tuple<double, double, double, bool>> out;
    for (const auto& j : jobs) out.emplace_back(j.scene.pressure, j.scene.frequency, j.scene.amplitude, j.reference);
    return out;
}

}  // namespace

TEST_CASE("grid: counts, with one reference job per pressure") {
    CHECK(vibroshear::expand_grid(grid({1, 10, 100}, {0.1, 0.5, 1, 5}, {0.2, 1})).size() == 27);  // 3 x 4 x 2 + 3
    // A frequency 0 in the axis yields only the reference job of each pressure.
    CHECK(vibroshear::expand_grid(grid({1, 10}, {0, 1, 2}, {0.5, 1})).size() == 10);  // 2 x 2 x 2 + 2
    CHECK(vibroshear::expand_grid(grid({1, 10}, {0}, {0.5, 1, 2})).size() == 2);
    CHECK(vibroshear::expand_grid(grid({3}, {0.5}, {1})).size() == 2);
}

TEST_CASE("grid: jobs ordered by pressure, reference first, then frequency, then amplitude") {
    const auto jobs = vibroshear::expand_grid(grid({10, 1}, {2, 0, 0.5}, {1, 0.25}));
    using P = std::tuple<double, double, double, bool>;
    const std::vector<P> expected = {
        P{1, 0, 0, true},      P{1, 0.5, 0.25, false}, P{1, 0.5, 1, false}, P{1, 2, 0.25, false},
        P{1, 2, 1, false},     P{10, 0, 0, true},      P{10, 0.5, 0.25, false}, P{10, 0.5, 1, false},
        P{10, 2, 0.25, false}, P{10, 2, 1, false},
    };
    CHECK(points(jobs) == expected);
}

TEST_CASE("grid: duplicate state points are merged") {
    const auto jobs = vibroshear::expand_grid(grid({1, 1, 2}, {1, 1, 0, 0}, {0.5, 0.5}));
    using P = std::tuple<double, double, double, bool>;
    const std::vector<P> expected = {P{1, 0, 0, true}, P{1, 1, 0.5, false}, P{2, 0, 0, true}, P{2, 1, 0.5, false}};
    CHECK(points(jobs) == expected);
    std::set<std::uint64_t> ids;
    for (const auto& j : jobs) ids.insert(j.id);
    CHECK(ids.size() == jobs.size());
}

TEST_CASE("grid: every job carries the config's scene and run, and its own state point") {
    SweepConfig c = grid({4}, {0.5}, {2});
    c.scene.particles = 123;
    c.scene.restitution = 0.6;
    c.run.production = 77;
    c.seed = 9;
    const auto jobs = vibroshear::expand_grid(c);
    REQUIRE(jobs.size() == 2);
    for (const auto& j : jobs) {
        CHECK(j.scene.particles == 123);
        CHECK(j.scene.restitution == 0.6);
        CHECK(j.scene.pressure == 4);
        CHECK(j.run.production == 77);
        CHECK(j.id == vibroshear::job_identity(j.scene, j.run, 9));
        CHECK(j.scene.seed == vibroshear::job_seed(9, j.id));
    }
    CHECK(jobs[0].reference);
    CHECK(jobs[0].scene.frequency == 0);
    CHECK(jobs[0].scene.amplitude == 0);
    CHECK_FALSE(jobs[1].reference);
    CHECK(jobs[1].scene.frequency == 0.5);
    CHECK(jobs[1].scene.amplitude == 2);
}

TEST_CASE("grid: identities are stable") {
    // Known FNV-1a 64 values.
    CHECK(vibroshear::fnv1a64("") == 0xcbf29ce484222325ull);
    CHECK(vibroshear::fnv1a64("a") == 0xaf63dc4c8601ec8cull);
    CHECK(vibroshear::fnv1a64("foobar") == 0x85944171f73967e8ull);
    // The canonical job: every default, pressure 1 at rest, sweep seed 1. A change of
    // this text or of its hash changes every identity and must be deliberate.
    const SceneParams scene;
    const RunParams run;
    CHECK(vibroshear::job_canonical_text(scene, run, 1) ==
          "vibroshear job v1\n"
          "scene.particles=3150\nscene.restitution=0.90000000000000002\nscene.friction=0\nscene.stiffness=10000\n"
          "scene.dt_fraction=0.02\nscene.gravity=0\nscene.wall_nx=20\nscene.wall_ny=12\n"
          "scene.initial_packing=0.29999999999999999\nscene.skin=0.20000000000000001\nscene.shear_speed=1\n"
          "scene.pressure=1\n"
          "scene.frequency=0\nscene.amplitude=0\nrun.transient=100\nrun.production=300\n"
          "run.sample_interval=0.050000000000000003\nrun.checkpoint_interval=20\nrun.histogram_bins=60\n"
          "sweep.seed=1\n");
    CHECK(vibroshear::job_identity(scene, run, 1) == 0x7d1025fb333c7cf2ull);
    CHECK(vibroshear::id_hex(0x7d1025fb333c7cf2ull) == "7d1025fb333c7cf2");
    CHECK(vibroshear::id_hex(0x2a) == "000000000000002a");
    // The scene's own seed is derived from the identity, so it is not part of it.
    SceneParams seeded = scene;
    seeded.seed = 77;
    CHECK(vibroshear::job_identity(seeded, run, 1) == vibroshear::job_identity(scene, run, 1));
}

TEST_CASE("grid: identities differ when any parameter changes") {
    const SceneParams scene;
    const RunParams run;
    const auto base = vibroshear::job_identity(scene, run, 1);
    const std::vector<std::pair<const char*, std::function<void(SceneParams&)>>> scene_changes = {
        {"particles", [](SceneParams& s) { s.particles += 1; }},
        {"restitution", [](SceneParams& s) { s.restitution = 0.8; }},
        {"friction", [](SceneParams& s) { s.friction = 0.1; }},
        {"stiffness", [](SceneParams& s) { s.stiffness = 2e4; }},
        {"dt_fraction", [](SceneParams& s) { s.dt_fraction = 0.01; }},
        {"gravity", [](SceneParams& s) { s.gravity = 1e-3; }},
        {"wall_nx", [](SceneParams& s) { s.wall_nx = 21; }},
        {"wall_ny", [](SceneParams& s) { s.wall_ny = 14; }},
        {"initial_packing", [](SceneParams& s) { s.initial_packing = 0.31; }},
        {"skin", [](SceneParams& s) { s.skin = 0.25; }},
        {"shear_speed", [](SceneParams& s) { s.shear_speed = 0; }},
        {"pressure", [](SceneParams& s) { s.pressure = 10; }},
        {"frequency", [](SceneParams& s) { s.frequency = 0.1; }},
        {"amplitude", [](SceneParams& s) { s.amplitude = 0.1; }},
        {"pressure by one ulp", [](SceneParams& s) { s.pressure = std::nextafter(1.0, 2.0); }},
        {"contact_law", [](SceneParams& s) { s.contact_law = vibroshear::ContactLaw::hertz; }},
        {"dispersity", [](SceneParams& s) { s.dispersity = 0.3; }},
    };
    std::set<std::uint64_t> ids{base};
    for (const auto& [name, change] : scene_changes) {
        CAPTURE(name);
        SceneParams s = scene;
        change(s);
        const auto id = vibroshear::job_identity(s, run, 1);
        CHECK(id != base);
        ids.insert(id);
    }
    const std::vector<std::pair<const char*, std::function<void(RunParams&)>>> run_changes = {
        {"transient", [](RunParams& r) { r.transient = 50; }},
        {"production", [](RunParams& r) { r.production = 200; }},
        {"sample_interval", [](RunParams& r) { r.sample_interval = 0.1; }},
        {"checkpoint_interval", [](RunParams& r) { r.checkpoint_interval = 10; }},
        {"histogram_bins", [](RunParams& r) { r.histogram_bins = 61; }},
        {"target_error", [](RunParams& r) { r.target_error = 0.01, r.max_production = 1200; }},
        {"target_error, other cap", [](RunParams& r) { r.target_error = 0.01, r.max_production = 900; }},
        {"target_error, other target", [](RunParams& r) { r.target_error = 0.02, r.max_production = 1200; }},
    };
    for (const auto& [name, change] : run_changes) {
        CAPTURE(name);
        RunParams r = run;
        change(r);
        const auto id = vibroshear::job_identity(scene, r, 1);
        CHECK(id != base);
        ids.insert(id);
    }
    const auto other_seed = vibroshear::job_identity(scene, run, 2);
    CHECK(other_seed != base);
    ids.insert(other_seed);
    CHECK(ids.size() == 1 + scene_changes.size() + run_changes.size() + 1);  // all different from each other too
}

TEST_CASE("grid: adaptive production enters the canonical text only when it is on") {
    const SceneParams scene;
    RunParams run;
    const std::string off = vibroshear::job_canonical_text(scene, run, 1);
    run.max_production = 999;  // ignored while target_error is 0 (the config refuses it anyway)
    CHECK(vibroshear::job_canonical_text(scene, run, 1) == off);
    CHECK(off.find("target_error") == std::string::npos);
    run.target_error = 0.05;
    run.max_production = 1200;
    const std::string on = vibroshear::job_canonical_text(scene, run, 1);
    CHECK(on.find("run.histogram_bins=60\nrun.target_error=0.050000000000000003\nrun.max_production=1200\nsweep.seed=1\n") !=
          std::string::npos);
}

TEST_CASE("grid: the contact law and the dispersity enter the canonical text only when not at their defaults") {
    SceneParams scene;
    const RunParams run;
    const std::string linear = vibroshear::job_canonical_text(scene, run, 1);
    CHECK(linear.find("contact_law") == std::string::npos);  // the identities of before it existed
    scene.contact_law = vibroshear::ContactLaw::hertz;
    const std::string hertz = vibroshear::job_canonical_text(scene, run, 1);
    CHECK(hertz.find("scene.tangential_stiffness") == std::string::npos);
    CHECK(hertz.find("\nscene.contact_law=1\nrun.transient=") != std::string::npos);
    // Size dispersity likewise, only when on.
    CHECK(linear.find("dispersity") == std::string::npos);
    scene.dispersity = 0.5;
    CHECK(vibroshear::job_canonical_text(scene, run, 1).find("\nscene.contact_law=1\nscene.dispersity=0.5\nrun.transient=") !=
          std::string::npos);
}

TEST_CASE("grid: per-job seeds are mix64 (splitmix64) of the sweep seed and the identity, and distinct") {
    CHECK(vibroshear::mix64(0) == 0xe220a8397b1dcdafull);
    CHECK(vibroshear::job_seed(1, 0x7d1025fb333c7cf2ull) == 0x78b2aacc6be2d780ull);
    CHECK(vibroshear::job_seed(1, 5) == vibroshear::mix64(1 ^ vibroshear::mix64(5)));
    SweepConfig c = grid({1, 3, 10, 30, 100}, {0, 0.01, 0.1, 1, 10}, {0.1, 0.5, 1, 2});
    const auto jobs = vibroshear::expand_grid(c);
    REQUIRE(jobs.size() == 5 * (4 * 4 + 1));
    std::set<std::uint64_t> seeds;
    for (const auto& j : jobs) seeds.insert(j.scene.seed);
    CHECK(seeds.size() == jobs.size());
    // Another sweep seed gives other identities and other seeds for the same state points.
    c.seed = 2;
    const auto again = vibroshear::expand_grid(c);
    REQUIRE(again.size() == jobs.size());
    for (std::size_t i = 0; i < jobs.size(); ++i) {
        CHECK(again[i].id != jobs[i].id);
        CHECK(again[i].scene.seed != jobs[i].scene.seed);
    }
    // And the same config expands to the same jobs every time.
    c.seed = 1;
    const auto same = vibroshear::expand_grid(c);
    for (std::size_t i = 0; i < jobs.size(); ++i) CHECK(same[i].id == jobs[i].id);
}
