// vibroshear bench: the dense state saved once and every timing started from it, two
// systems at once with --threads 2, and --pair-statistics checked by brute force.
#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <vector>

#include <nlohmann/json.hpp>

#include "sweep/run/bench.hpp"

#include "cli_helpers.hpp"
#include "sweep_helpers.hpp"

namespace fs = std::filesystem;
using namespace vibroshear;

using namespace vibroshear::testing;
using namespace vibroshear::testing::sweep_tests;

TEST_CASE("bench: the dense state is saved once, then every timing starts from it and measures the same steps") {
    const fs::path dir = scratch("bench");
    BenchOptions b;
    b.scene.particles = 600;
    b.transient = 2.0;
    b.measure = 0.4;
    b.repeats = 2;
    b.state = (dir / "dense.ckpt").string();
    const nlohmann::json first = run_bench(b);  // runs the transient, writes the state
    CHECK(fs::exists(b.state));
    const nlohmann::json second = run_bench(b);  // from the state, no transient
    const nlohmann::json third = run_bench(b);
    for (const char* key : {"ns_per_particle_step", "ns_per_particle_step_mean", "ns_per_sphere_step", "H", "mu",
                            "listed_pairs_per_particle", "contact_pairs_per_particle", "wall_pairs_per_particle",
                            "steps_per_rebuild", "steps_per_contact_build", "system_bytes", "steps_timed"})
        CHECK_MESSAGE(second.contains(key), key);
    CHECK(second["particles"] == 600);
    CHECK(second["ns_per_particle_step"].get<double>() > 0.0);
    CHECK(second["ns_per_particle_step"].get<double>() <= second["ns_per_particle_step_mean"].get<double>());
    CHECK(second["steps_timed"].get<std::int64_t>() == std::llround(0.4 / 2 / second["dt"].get<double>()));  // one piece
    // The same state and steps give the same physics, bit for bit; the first run's state
    // was saved after its transient, so it agrees too.
    CHECK(second["H"] == third["H"]);
    CHECK(second["mu"] == third["mu"]);
    CHECK(first["H"] == second["H"]);
    CHECK(std::isfinite(second["mu"].get<double>()));
    CHECK(second["H"].get<double>() > 1.0);
}

TEST_CASE("bench --threads 2: two independent systems at once, each timed over the same steps from the same state") {
    BenchOptions b;
    b.scene.particles = 400;
    b.transient = 1.0;
    b.measure = 0.2;
    b.repeats = 1;
    b.threads = 2;
    const nlohmann::json r = run_bench(b);
    REQUIRE(r.contains("ns_per_particle_step_parallel"));
    CHECK(r["threads"] == 2);
    CHECK(r["ns_per_particle_step_each"].size() == 2);
    for (const auto& x : r["ns_per_particle_step_each"]) CHECK(x.get<double>() > 0.0);
    const double efficiency = r["parallel_efficiency"].get<double>();
    CHECK(efficiency == doctest::Approx(r["ns_per_particle_step"].get<double>() / r["ns_per_particle_step_parallel"].get<double>()));
    CHECK(efficiency > 0.0);
    b.threads = 1;
    CHECK(!run_bench(b).contains("parallel_efficiency"));
}

TEST_CASE("bench --pair-statistics: the gaps' bins recount by brute force, displacements obey the triangle inequality") {
    SceneParams params;
    params.particles = 400;
    const Scene scene = make_scene(params);
    System system(scene);
    system.advance(std::llround(2.0 / scene.dt));  // into a sheared state
    const nlohmann::json s = pair_statistics(scene, system.save(), 5);
    const auto edges = s["gap_edges"].get<std::vector<double>>();
    const auto bins = s["pairs_per_particle"].get<std::vector<double>>();
    REQUIRE(bins.size() == edges.size());  // overlapping, then one bin between each two edges
    CHECK(std::is_sorted(edges.begin(), edges.end()));
    // Every pair by brute force, with the nearest periodic image.
    const int n = system.size();
    std::vector<double> counted(bins.size(), 0.0);
    for (int i = 0; i < n; ++i)
        for (int j = i + 1; j < n; ++j) {
            double dx = system.x()[i] - system.x()[j], dy = system.y()[i] - system.y()[j];
            const double dz = system.z()[i] - system.z()[j];
            dx -= scene.Lx * std::round(dx / scene.Lx);
            dy -= scene.Ly * std::round(dy / scene.Ly);
            const double gap = std::sqrt(dx * dx + dy * dy + dz * dz) - 1.0;
            if (gap >= edges.back()) continue;
            const auto b = static_cast<std::size_t>(std::upper_bound(edges.begin(), edges.end(), gap) - edges.begin());
            counted[b] += 1.0;
        }
    for (std::size_t b = 0; b < bins.size(); ++b) CHECK_MESSAGE(bins[b] * n == doctest::Approx(counted[b]), "bin ", b);
    CHECK(counted[0] > 0.0);  // the sheared layer has contacts
    const double in_reach = s["within_reach_per_particle"].get<double>();
    CHECK(in_reach >= bins[0]);  // every overlapping pair is within reach
    const double own = s["within_own_reach_per_particle"].get<double>();
    CHECK(own >= bins[0]);
    CHECK(own <= in_reach);  // |v_i| + |v_j| <= 2 max|v|
    CHECK(s["reach_gap"].get<double>() > 0.0);
    REQUIRE(s["displacement"].size() == 2);
    CHECK(s["displacement"][0]["steps"] == 1);
    CHECK(s["displacement"][1]["steps"] == 5);
    for (const auto& m : s["displacement"]) {
        REQUIRE(m["sphere"].is_object());
        const double sphere_max = m["sphere"]["max"].get<double>(), pair_max = m["pair"]["max"].get<double>();
        CHECK(sphere_max > 0.0);
        CHECK(m["sphere"]["median"].get<double>() <= m["sphere"]["p99"].get<double>());
        CHECK(m["sphere"]["p99"].get<double>() <= sphere_max);
        CHECK(m["pair"]["p99"].get<double>() <= pair_max);
        CHECK(pair_max <= 2.0 * sphere_max * (1.0 + 1e-12));  // |D_i - D_j| <= |D_i| + |D_j|
        // A sphere moves at most its largest speed times the time (up to the speed's change).
        CHECK(sphere_max < 10.0 * m["steps"].get<double>() * scene.dt);
    }
    // Only with the flag.
    BenchOptions b;
    b.scene.particles = 400;
    b.transient = 1.0;
    b.measure = 0.1;
    b.repeats = 1;
    CHECK(!run_bench(b).contains("pair_statistics"));
    b.pair_statistics = true;
    CHECK(run_bench(b).contains("pair_statistics"));
}
