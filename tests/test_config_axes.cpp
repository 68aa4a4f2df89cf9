// The config's axes: lists, linspaces and logspaces, bad axes named with their value, the
// limit on the number of jobs, run.reference_replicas, numerical settings as axes.
#include <doctest/doctest.h>

#include <cstdint>
#include <set>
#include <string>
#include <vector>

#include "sweep/config/config.hpp"

#include "config_helpers.hpp"
#include "sweep/plan/grid.hpp"

using nlohmann::json;
using vibroshear::ConfigError;
using vibroshear::parse_config;
using vibroshear::testing::error_of;
using vibroshear::testing::config_tests::minimal;
using vibroshear::testing::config_tests::with;

TEST_CASE("config: axes as lists, linspaces and logspaces") {
    json j = minimal();
    j["grid"] = json::parse(R"({"pressure": {"linspace": [1, 2, 5]}, "frequency": {"logspace": [0.01, 10, 4]},
                               "amplitude": [2, 0.5]})");
    const auto c = parse_config(j);
    CHECK(c.pressure.kind == vibroshear::Axis::Kind::linspace);
    CHECK(c.pressure.values == std::vector<double>{1, 1.25, 1.5, 1.75, 2});
    CHECK(c.frequency.kind == vibroshear::Axis::Kind::logspace);
    REQUIRE(c.frequency.values.size() == 4);
    CHECK(c.frequency.values.front() == 0.01);  // endpoints exactly a and b
    CHECK(c.frequency.values.back() == 10);
    CHECK(c.frequency.values[1] == doctest::Approx(0.1));
    CHECK(c.frequency.values[2] == doctest::Approx(1));
    CHECK(c.amplitude.kind == vibroshear::Axis::Kind::list);
    CHECK(c.amplitude.values == std::vector<double>{2, 0.5});  // in the order given
    // n = 1 gives a alone.
    CHECK(parse_config(with("/grid/pressure", json{{"logspace", {3, 30, 1}}})).pressure.values == std::vector<double>{3});
    CHECK(parse_config(with("/grid/pressure", json{{"linspace", {3, 30, 1}}})).pressure.values == std::vector<double>{3});
    // The endpoints of a long logspace are still exact.
    const auto many = parse_config(with("/grid/pressure", json{{"logspace", {0.3, 70, 33}}})).pressure.values;
    CHECK(many.front() == 0.3);
    CHECK(many.back() == 70);
}

TEST_CASE("config: bad axes are named with their value") {
    CHECK(error_of(with("/grid/pressure", json{{"logspace", {1, 100, 0}}})) == "grid.pressure.logspace: [1, 100, 0] needs n >= 1");
    CHECK(error_of(with("/grid/pressure", json{{"linspace", {1, 100, 2.5}}})) ==
          "grid.pressure.linspace: [1, 100, 2.5] needs an integer n");
    CHECK(error_of(with("/grid/pressure", json{{"linspace", {100, 1, 3}}})) == "grid.pressure.linspace: [100, 1, 3] needs a <= b");
    CHECK(error_of(with("/grid/frequency", json{{"logspace", {0, 1, 3}}})) ==
          "grid.frequency.logspace: [0, 1, 3] needs a > 0 and b > 0");
    CHECK(error_of(with("/grid/pressure", json{{"linspace", {1, 100}}})) == "grid.pressure.linspace: [1, 100] is not of the form [a, b, n]");
    CHECK(error_of(with("/grid/pressure", json{{"linspace", {1, 100, 1e6}}})) ==
          "grid.pressure.linspace: [1, 100, 1000000] needs n <= 100000");
    CHECK(error_of(with("/grid/pressure", json{{"linspace", {1, 2, 2}}, {"logspace", {1, 2, 2}}})) ==
          R"(grid.pressure: {"linspace": [1, 2, 2], "logspace": [1, 2, 2]} needs exactly one of "linspace" or "logspace")");
    CHECK(error_of(with("/grid/pressure", json::array())) == "grid.pressure: [] is empty, expected at least one value");
    CHECK(error_of(with("/grid/pressure", {1, 0})) == "grid.pressure[1]: 0 must be > 0");
    CHECK(error_of(with("/grid/pressure", json{{"linspace", {0, 10, 3}}})) ==
          "grid.pressure.linspace: [0, 10, 3] gives the value 0, which must be > 0");
    CHECK(error_of(with("/grid/frequency", {1, -1})) == "grid.frequency[1]: -1 must be >= 0");
    json vibrated = with("/grid/frequency", {0, 1});
    CHECK(error_of(with("/grid/amplitude", {0.5, 0}, vibrated)) ==
          "grid.amplitude[1]: 0 must be > 0 (the frequency axis has values > 0)");
    CHECK(error_of(with("/grid/amplitude", {-1})) == "grid.amplitude[0]: -1 must be >= 0");
    CHECK(error_of(with("/grid/amplitude", {0})).empty());  // unused when every frequency is 0
    json no_grid = minimal();
    no_grid.erase("grid");
    CHECK(error_of(no_grid).starts_with("grid: missing; the grid needs the axes"));
    json no_axis = minimal();
    no_axis["grid"].erase("amplitude");
    CHECK(error_of(no_axis).starts_with("grid.amplitude: missing; every axis is required"));
}

TEST_CASE("config: a grid of more than 100000 jobs is refused") {
    json j = minimal();
    j["grid"] = json::parse(R"({"pressure": {"linspace": [1, 10, 100]}, "frequency": {"logspace": [0.1, 1, 100]},
                               "amplitude": {"linspace": [0.1, 1, 11]}})");
    CHECK(error_of(j) == "grid: 110100 jobs (100 pressures x (100 frequencies > 0 x 11 amplitudes x 1 replicas + 1 reference x 1 "
                         "replicas) "
                         "is more than the limit of 100000");
    j["grid"]["amplitude"] = json{{"linspace", {0.1, 1, 9}}};  // 100 x (100 x 9 + 1) = 90100
    j["scene"] = {{"particles", 100}, {"wall_cells", {6, 6}}};  // a layer >= 2 d thick in a small box
    CHECK(error_of(j).empty());
}

TEST_CASE("config: run.reference_replicas - the f = 0 points' replicas, run.replicas by default, never fewer") {
    json j = minimal();
    j["grid"] = json::parse(R"({"pressure": [1, 10], "frequency": [0.5], "amplitude": [0.5, 1]})");
    j["run"]["replicas"] = 2;
    const vibroshear::SweepConfig plain = parse_config(j);
    CHECK(plain.reference_replicas == 2);
    CHECK(plain.resolved["run"]["reference_replicas"] == 2);
    j["run"]["reference_replicas"] = 5;
    const vibroshear::SweepConfig more = parse_config(j);
    CHECK(more.reference_replicas == 5);
    const auto jobs = vibroshear::expand_grid(more);
    CHECK(jobs.size() == 2 * (5 + 2 * 2));  // pressures x (reference x 5 + amplitudes x 2)
    // The vibrated jobs and the reference's first two replicas are those of the plain config.
    const auto plain_jobs = vibroshear::expand_grid(plain);
    std::set<std::uint64_t> ids;
    for (const auto& job : jobs) ids.insert(job.id);
    for (const auto& job : plain_jobs) CHECK(ids.count(job.id) == 1);
    int references = 0;
    for (const auto& job : jobs)
        if (job.reference) {
            ++references;
            CHECK(job.replica < 5);
        } else {
            CHECK(job.replica < 2);
        }
    CHECK(references == 2 * 5);
    CHECK(parse_config(more.resolved).resolved == more.resolved);
    j["run"]["reference_replicas"] = 1;
    CHECK(error_of(j) == "run.reference_replicas: 1 is fewer than run.replicas (2): a reference point has at least the "
                         "replicas of the others");
    j["run"]["reference_replicas"] = 0;
    CHECK(error_of(j).starts_with("run.reference_replicas: "));
}

TEST_CASE("config: numerical settings as axes expand the grid for every combination") {
    json j = minimal();
    j["grid"] = json::parse(R"({"pressure": [1, 10], "frequency": [0, 0.5], "amplitude": [1]})");
    j["scene"]["particles"] = {800, 3150};
    j["scene"]["wall_cells"] = {20, 12};
    j["scene"]["dt_fraction"] = json::parse(R"({"logspace": [0.01, 0.04, 3]})");
    j["run"]["production"] = {50, 100};
    j["run"]["replicas"] = 2;
    const vibroshear::SweepConfig c = parse_config(j);
    CHECK(c.settings.any());
    CHECK(c.settings.particles.values == std::vector<double>{800, 3150});
    CHECK(c.settings.dt_fraction.values.size() == 3);
    // the resolved config keeps the axes as written, and parses back to the same
    CHECK(c.resolved["scene"]["particles"] == json({800, 3150}));
    CHECK(c.resolved["scene"]["dt_fraction"] == json::parse(R"({"logspace": [0.01, 0.04, 3]})"));
    CHECK(c.resolved["run"]["production"] == json({50, 100}));
    CHECK(parse_config(c.resolved).resolved == c.resolved);
    const auto combos = vibroshear::setting_combinations(c);
    REQUIRE(combos.size() == 2 * 3 * 2);
    // the smaller N gets walls scaled by (800/3150)^(1/3) = 0.634: 13 x 8
    CHECK(combos.front().particles == 800);
    CHECK(combos.front().wall_nx == 13);
    CHECK(combos.front().wall_ny == 8);
    CHECK(combos.back().particles == 3150);
    CHECK(combos.back().wall_nx == 20);
    CHECK(combos.back().wall_ny == 12);
    const auto jobs = vibroshear::expand_grid(c);
    CHECK(jobs.size() == 12 * 2 * 2 * 2);  // combinations x pressures x (reference + 1) x replicas
    // the combinations outermost, each with its own reference points and identities
    CHECK(jobs[0].scene.particles == 800);
    CHECK(jobs[0].reference);
    CHECK(jobs[0].run.production == 50);
    CHECK(jobs[8].run.production == 100);
    std::set<std::uint64_t> ids;
    for (const auto& job : jobs) ids.insert(job.id);
    CHECK(ids.size() == jobs.size());
    // a plain config gets exactly its scene's values
    CHECK(vibroshear::setting_combinations(parse_config(minimal())).size() == 1);
    // a bad value of an axis is named with its place in the axis
    CHECK(error_of(with("/scene/dt_fraction", {0.02, 0.5})).find("scene.dt_fraction: 0.5 is outside (0, 0.1]") !=
          std::string::npos);
    CHECK(error_of(with("/scene/dt_fraction", {0.02, 0.5})).find("value 1 of the axis scene.dt_fraction") !=
          std::string::npos);
    CHECK(error_of(with("/scene/particles", {800, 1000.5})).find("scene.particles[1]: 1000.5 is not an integer") !=
          std::string::npos);
    CHECK(error_of(with("/scene/stiffness", json::parse(R"({"logspace": [1e2, 1e5, 4]})"))) == "");
}
