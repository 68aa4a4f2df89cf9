// The config: defaults, every kind of error and its message, round trip, diffs, files.
#include <doctest/doctest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <set>
#include <string>
#include <vector>

#include "sweep/config/config.hpp"

#include "config_helpers.hpp"
#include "sweep/plan/grid.hpp"

using nlohmann::json;
using vibroshear::ConfigError;
using vibroshear::parse_config;

namespace {

json minimal() { return json::parse(R"({"grid": {"pressure": [1], "frequency": [0], "amplitude": [0]}})"); }

using vibroshear::testing::error_of;

// minimal() with the value at a JSON pointer replaced.
json with(const std::string& pointer, const json& value, json j = minimal()) {
    return vibroshear::testing::with_value(std::move(j), pointer, value);
}

std::filesystem::path temp_file(const std::string& name, const std::string& text) {
    const auto path = std::filesystem::temp_directory_path() / ("vibroshear_test_config_" + name);
    std::ofstream(path, std::ios::binary) << text;
    return path;
}

std::string load_error(const std::filesystem::path& path) {
    try {
        vibroshear::load_config(path);
    } catch (const ConfigError& e) {
        return e.what();
    }
    return "";
}

}  // namespace

TEST_CASE("config: a grid alone gets every default") {
    const auto c = parse_config(minimal());
    const vibroshear::SceneParams scene;
    CHECK(c.scene.particles == 3150);
    CHECK(c.scene.restitution == 0.9);
    CHECK(c.scene.friction == 0.0);
    CHECK(c.scene.stiffness == 1e4);
    CHECK(c.scene.dt_fraction == 0.02);
    CHECK(c.scene.gravity == 0.0);
    CHECK(c.scene.wall_nx == 20);
    CHECK(c.scene.wall_ny == 12);
    CHECK(c.scene.initial_packing == scene.initial_packing);
    CHECK(c.scene.skin == scene.skin);
    CHECK(c.scene.pressure == scene.pressure);  // state point stays at its default: set per job
    CHECK(c.scene.frequency == scene.frequency);
    CHECK(c.scene.amplitude == scene.amplitude);
    CHECK(c.run.transient == 100.0);
    CHECK(c.run.production == 300.0);
    CHECK(c.run.sample_interval == 0.05);
    CHECK(c.run.checkpoint_interval == 20.0);
    CHECK(c.run.histogram_bins == 60);
    CHECK(c.seed == 1);
    CHECK(c.bootstrap.resamples == 1000);
    CHECK(c.bootstrap.confidence == 0.95);
    CHECK(c.analysis.efficiency == 1.0);
    CHECK(c.analysis.phase.superlubric_mu == 0.01);
    CHECK(c.analysis.phase.weakening_ratio == 0.9);
    CHECK(c.analysis.phase.weakening_sigmas == 2.0);
    CHECK(c.analysis.drift_sigmas == 3.0);
    CHECK(c.analysis.fit_gamma_min == 0.2);
    CHECK(c.output.time_series);
    CHECK(c.output.snapshot_times.empty());
    CHECK(c.resolved == vibroshear::to_json(c));
    CHECK(c.resolved["scene"]["wall_cells"] == json::array({20, 12}));
    CHECK(c.resolved["bootstrap"]["resamples"] == 1000);
}

TEST_CASE("config: every key is read") {
    const auto c = parse_config(json::parse(R"({
      "scene": {"particles": 500, "restitution": 0.7, "friction": 0, "stiffness": 2e3, "dt_fraction": 0.01,
                "gravity": 0.5, "wall_cells": [8, 6], "initial_packing": 0.25, "skin": 0.3},
      "run": {"transient": 5, "production": 10, "sample_interval": 0.1, "checkpoint_interval": 2, "histogram_bins": 30},
      "grid": {"pressure": [2], "frequency": [0.5], "amplitude": [1]},
      "seed": 18446744073709551615,
      "bootstrap": {"resamples": 50, "confidence": 0.9},
      "analysis": {"efficiency": 0.5, "superlubric_mu": 0.02, "weakening_ratio": 0.8, "weakening_sigmas": 1,
                   "drift_sigmas": 4, "fit_gamma_min": 0.3},
      "output": {"time_series": false, "snapshots": [0, 2.5]}})"));
    CHECK(c.scene.particles == 500);
    CHECK(c.scene.restitution == 0.7);
    CHECK(c.scene.stiffness == 2e3);
    CHECK(c.scene.dt_fraction == 0.01);
    CHECK(c.scene.gravity == 0.5);
    CHECK(c.scene.wall_nx == 8);
    CHECK(c.scene.wall_ny == 6);
    CHECK(c.scene.initial_packing == 0.25);
    CHECK(c.scene.skin == 0.3);
    CHECK(c.run.transient == 5);
    CHECK(c.run.production == 10);
    CHECK(c.run.sample_interval == 0.1);
    CHECK(c.run.checkpoint_interval == 2);
    CHECK(c.run.histogram_bins == 30);
    CHECK(c.seed == std::numeric_limits<std::uint64_t>::max());
    CHECK(c.bootstrap.resamples == 50);
    CHECK(c.bootstrap.confidence == 0.9);
    CHECK(c.analysis.efficiency == 0.5);
    CHECK(c.analysis.phase.superlubric_mu == 0.02);
    CHECK(c.analysis.phase.weakening_ratio == 0.8);
    CHECK(c.analysis.phase.weakening_sigmas == 1);
    CHECK(c.analysis.drift_sigmas == 4);
    CHECK(c.analysis.fit_gamma_min == 0.3);
    CHECK_FALSE(c.output.time_series);
    CHECK(c.output.snapshot_times == std::vector<double>{0, 2.5});
    // An integral float counts as an integer.
    CHECK(parse_config(with("/scene/particles", 1e3)).scene.particles == 1000);
}

TEST_CASE("config: unknown keys are named, with the closest known key") {
    CHECK(error_of(with("/scene/restitutoin", 0.9)) == R"(unknown key "scene.restitutoin" (did you mean "restitution"?))");
    CHECK(error_of(with("/sede", 1)) == R"(unknown key "sede" (did you mean "seed"?))");
    CHECK(error_of(with("/run/prodution", 1)) == R"(unknown key "run.prodution" (did you mean "production"?))");
    CHECK(error_of(with("/grid/presure", json::array({1}))) ==
          R"(unknown key "grid.presure" (did you mean "pressure"?))");
    CHECK(error_of(with("/analysis/eficiency", 1)) == R"(unknown key "analysis.eficiency" (did you mean "efficiency"?))");
    CHECK(error_of(with("/output/snapshot", json::array())) == R"(unknown key "output.snapshot" (did you mean "snapshots"?))");
    CHECK(error_of(with("/bootstrap/resample", 10)) == R"(unknown key "bootstrap.resample" (did you mean "resamples"?))");
    CHECK(error_of(with("/grid/pressure", json{{"linspsce", {1, 2, 2}}})) ==
          R"(unknown key "grid.pressure.linspsce" (did you mean "linspace"?))");
    // Nothing close: the known keys are listed instead.
    CHECK(error_of(with("/output/zzzzzzzzzzzz", 1)) == R"(unknown key "output.zzzzzzzzzzzz" (known keys: "time_series" "snapshots" "energy"))");
}

TEST_CASE("config: wrong types are named with the value and the type expected") {
    CHECK(error_of(with("/run/production", "300")) == R"(run.production: "300" is a string, expected a number)");
    CHECK(error_of(with("/scene/particles", 10.5)) == "scene.particles: 10.5 is not an integer");
    CHECK(error_of(with("/scene/particles", "100")) == R"(scene.particles: "100" is a string, expected an integer)");
    CHECK(error_of(with("/scene/wall_cells", "6x4")) == R"(scene.wall_cells: "6x4" is a string, expected an array [nx, ny])");
    CHECK(error_of(with("/scene/wall_cells", {6.5, 4})) == "scene.wall_cells[0]: 6.5 is not an integer");
    CHECK(error_of(with("/scene/wall_cells", {6, 4, 2})) == "scene.wall_cells: [6, 4, 2] needs exactly two integers [nx, ny]");
    CHECK(error_of(with("/scene", json::array())) == "scene: [] is an array, expected an object");
    CHECK(error_of(with("/output/time_series", "yes")) == R"(output.time_series: "yes" is a string, expected a boolean)");
    CHECK(error_of(with("/bootstrap/resamples", 100.5)) == "bootstrap.resamples: 100.5 is not an integer");
    CHECK(error_of(with("/grid/pressure", "1")) ==
          R"(grid.pressure: "1" is a string, expected a list of numbers, {"linspace": [a, b, n]} or {"logspace": [a, b, n]})");
    CHECK(error_of(with("/grid/pressure", {1, "2"})) == R"(grid.pressure[1]: "2" is a string, expected a number)");
    CHECK(error_of(with("/seed", -1)) == "seed: -1 is negative, expected a non-negative integer");
    CHECK(error_of(with("/seed", 1.5)) == "seed: 1.5 is not an integer");
    CHECK(error_of(with("/seed", 3e19)) == "seed: 3e+19 does not fit in 64 bits");
    CHECK(error_of(with("/seed", true)) == "seed: true is a boolean, expected a non-negative integer");
    CHECK(error_of(json::array()) == "config: [] is an array, expected an object");
    CHECK(error_of(with("/scene/restitution", std::nan(""))) == "scene.restitution: nan is not a finite number");
    CHECK(error_of(with("/run/transient", INFINITY)) == "run.transient: inf is not a finite number");
}

TEST_CASE("config: out-of-range values are named with their range") {
    struct Case {
        const char* pointer;
        json value;
        const char* message;
    };
    const std::vector<Case> cases = {
        {"/scene/particles", 0, "scene.particles: 0 must be >= 1"},
        {"/scene/particles", 3e9, "scene.particles: 3000000000 is too large (at most 2147483647)"},
        {"/scene/restitution", 1.5, "scene.restitution: 1.5 is outside (0, 1]"},
        {"/scene/restitution", 0, "scene.restitution: 0 is outside (0, 1]"},
        {"/scene/friction", -0.1, "scene.friction: -0.1 must be >= 0"},
        {"/scene/stiffness", 0, "scene.stiffness: 0 must be > 0"},
        {"/scene/dt_fraction", 0.2, "scene.dt_fraction: 0.2 is outside (0, 0.1]"},
        {"/scene/gravity", -1, "scene.gravity: -1 must be >= 0"},
        {"/scene/wall_cells", {2, 4}, "scene.wall_cells[0]: 2 must be >= 3"},
        {"/scene/wall_cells", {6, 0}, "scene.wall_cells[1]: 0 must be >= 2"},
        {"/scene/wall_cells", {6, 3}, "scene.wall_cells[1]: 3 must be even (rows of the hexagonal walls)"},
        {"/scene/initial_packing", 0.5, "scene.initial_packing: 0.5 is outside (0, 0.4]"},
        {"/scene/skin", 0, "scene.skin: 0 is outside (0, 1]"},
        {"/run/transient", -1, "run.transient: -1 must be >= 0"},
        {"/run/production", 0, "run.production: 0 must be > 0"},
        {"/run/sample_interval", 500, "run.sample_interval: 500 is longer than run.production (300)"},
        {"/run/sample_interval", -0.05, "run.sample_interval: -0.05 must be > 0"},
        {"/run/checkpoint_interval", 0, "run.checkpoint_interval: 0 must be > 0"},
        {"/run/histogram_bins", 0, "run.histogram_bins: 0 must be >= 1"},
        {"/bootstrap/resamples", 9, "bootstrap.resamples: 9 must be >= 10"},
        {"/bootstrap/confidence", 1, "bootstrap.confidence: 1 is outside (0, 1)"},
        {"/analysis/efficiency", 0, "analysis.efficiency: 0 is outside (0, 1]"},
        {"/analysis/superlubric_mu", 0, "analysis.superlubric_mu: 0 must be > 0"},
        {"/analysis/weakening_ratio", 1.1, "analysis.weakening_ratio: 1.1 is outside (0, 1]"},
        {"/analysis/weakening_sigmas", -1, "analysis.weakening_sigmas: -1 must be >= 0"},
        {"/analysis/drift_sigmas", 0, "analysis.drift_sigmas: 0 must be > 0"},
        {"/analysis/fit_gamma_min", -0.1, "analysis.fit_gamma_min: -0.1 must be >= 0"},
        {"/output/snapshots", {1, -2}, "output.snapshots[1]: -2 must be >= 0"},
    };
    for (const auto& c : cases) {
        CAPTURE(c.pointer);
        CHECK(error_of(with(c.pointer, c.value)) == c.message);
    }
}

TEST_CASE("config: frictional spheres and their tangential stiffness") {
    CHECK(error_of(with("/scene/friction", 0.3)).empty());
    CHECK(parse_config(with("/scene/friction", 0.3)).scene.friction == 0.3);
    CHECK(parse_config(minimal()).scene.tangential_stiffness == 2.0 / 7.0);
    CHECK(parse_config(with("/scene/tangential_stiffness", 0.5)).scene.tangential_stiffness == 0.5);
    CHECK(error_of(with("/scene/tangential_stiffness", 0.0)) == "scene.tangential_stiffness: 0 k_t/k_n is outside (0, 1]");
    CHECK(error_of(with("/scene/tangential_stiffness", 2)) == "scene.tangential_stiffness: 2 k_t/k_n is outside (0, 1]");
}

TEST_CASE("config: the contact law, linear by default or hertz, and errors naming key and value") {
    CHECK(parse_config(minimal()).scene.contact_law == vibroshear::ContactLaw::linear);
    CHECK(parse_config(minimal()).resolved["scene"]["contact_law"] == "linear");
    CHECK(parse_config(with("/scene/contact_law", "linear")).scene.contact_law == vibroshear::ContactLaw::linear);
    const vibroshear::SweepConfig hertz = parse_config(with("/scene/contact_law", "hertz"));
    CHECK(hertz.scene.contact_law == vibroshear::ContactLaw::hertz);
    CHECK(hertz.resolved["scene"]["contact_law"] == "hertz");
    CHECK(error_of(with("/scene/contact_law", "hooke")) ==
          "scene.contact_law: \"hooke\" is not a contact law: use \"linear\" or \"hertz\"");
    CHECK(error_of(with("/scene/contact_law", 1)).find("scene.contact_law") == 0);
    CHECK(error_of(with("/scene/contact_law", 1)).find("\"linear\" or \"hertz\"") != std::string::npos);
}

TEST_CASE("config: size dispersity, off by default, and errors naming key and value") {
    CHECK(parse_config(minimal()).scene.dispersity == 0.0);
    CHECK(parse_config(minimal()).resolved["scene"]["dispersity"] == json::parse(R"({"distribution": "uniform", "width": 0.0})"));
    const vibroshear::SweepConfig c = parse_config(with("/scene/dispersity", json::parse(R"({"distribution": "uniform", "width": 0.4})")));
    CHECK(c.scene.dispersity == 0.4);
    CHECK(c.resolved["scene"]["dispersity"]["width"] == 0.4);
    CHECK(parse_config(with("/scene/dispersity", json::parse(R"({"width": 0.2})"))).scene.dispersity == 0.2);
    CHECK(error_of(with("/scene/dispersity", json::parse(R"({"width": 1.5})"))) ==
          "scene.dispersity.width: 1.5 is outside [0, 1] (diameters uniform in [1 - w/2, 1 + w/2] d)");
    CHECK(error_of(with("/scene/dispersity", json::parse(R"({"distribution": "lognormal"})"))) ==
          "scene.dispersity.distribution: \"lognormal\" is not a distribution: use \"uniform\"");
    CHECK(error_of(with("/scene/dispersity", 0.2)).find("scene.dispersity") == 0);
    CHECK(error_of(with("/scene/dispersity", json::parse(R"({"widht": 0.2})"))).find("unknown key \"scene.dispersity.widht\"") == 0);
}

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

TEST_CASE("config: the engine checks the scene at every state point, and its refusal is a config error") {
    // A box too narrow for the engine's cell list (docs/model.md §7: a scene that does not fit is refused).
    const std::string narrow = error_of(with("/scene", {{"wall_cells", {3, 2}}, {"particles", 10}}));
    CHECK(narrow.starts_with("scene."));
    CHECK(narrow.ends_with(" (at pressure 1, frequency 0, amplitude 0)"));
    // A vibration whose period the engine refuses is caught for that state point only.
    json fast = with("/grid/frequency", {1, 1e9});
    fast = with("/grid/amplitude", {0.5}, fast);
    const std::string too_fast = error_of(fast);
    CHECK(too_fast.starts_with("scene."));
    CHECK(too_fast.ends_with(" (at pressure 1, frequency 1000000000, amplitude 0.5)"));
    CHECK(error_of(with("/grid/frequency", {1, 2}, fast)).empty());
}

TEST_CASE("config: to_json and parse_config round trip") {
    json j = json::parse(R"({
      "scene": {"particles": 400, "restitution": 0.55, "stiffness": 3.3e3, "wall_cells": [10, 6], "gravity": 0.1},
      "run": {"transient": 7.5, "production": 12.25, "sample_interval": 0.07},
      "grid": {"pressure": {"linspace": [0.5, 5, 4]}, "frequency": {"logspace": [0.013, 7.1, 6]},
               "amplitude": [0.3, 0.1]},
      "seed": 12345678901234567890,
      "bootstrap": {"resamples": 99, "confidence": 0.683},
      "analysis": {"efficiency": 0.37, "weakening_sigmas": 1.5},
      "output": {"time_series": false, "snapshots": [0.1, 1e-3]}})");
    const auto a = parse_config(j);
    const auto b = parse_config(vibroshear::to_json(a));
    CHECK(vibroshear::to_json(b) == vibroshear::to_json(a));
    CHECK(b.resolved == a.resolved);
    CHECK(b.seed == 12345678901234567890ull);
    CHECK(b.scene.restitution == 0.55);
    CHECK(b.scene.wall_ny == 6);
    CHECK(b.run.production == 12.25);
    CHECK(b.frequency.kind == vibroshear::Axis::Kind::logspace);
    CHECK(b.frequency.values == a.frequency.values);
    CHECK(b.pressure.values == a.pressure.values);
    CHECK(b.amplitude.values == std::vector<double>{0.3, 0.1});
    CHECK(b.bootstrap.resamples == 99);
    CHECK(b.analysis.efficiency == 0.37);
    CHECK(b.output.snapshot_times == a.output.snapshot_times);
    // Axes are stored as given, so that a change reads as the user wrote it.
    CHECK(a.resolved["grid"]["frequency"] == json{{"logspace", {0.013, 7.1, 6}}});
    CHECK(a.resolved["grid"]["amplitude"] == json::array({0.3, 0.1}));
    CHECK(vibroshear::expand_grid(a).size() == vibroshear::expand_grid(b).size());
}

TEST_CASE("config: adaptive production (run.target_error, run.max_production)") {
    const auto off = parse_config(minimal());
    CHECK(off.run.target_error == 0);
    // off resolves without them, as before they existed (an earlier sweep's journal resumes)
    CHECK_FALSE(off.resolved["run"].contains("target_error"));
    CHECK_FALSE(off.resolved["run"].contains("max_production"));

    json j = minimal();
    j["run"] = {{"production", 50}, {"target_error", 0.02}};
    const auto on = parse_config(j);
    CHECK(on.run.target_error == 0.02);
    CHECK(on.run.max_production == 200);  // default: 4 x production
    CHECK(on.resolved["run"]["target_error"] == 0.02);
    CHECK(on.resolved["run"]["max_production"] == 200);
    j["run"]["max_production"] = 50;      // equal to production is allowed
    CHECK(parse_config(j).run.max_production == 50);
    j["run"]["max_production"] = 123.5;
    const auto b = parse_config(vibroshear::to_json(parse_config(j)));
    CHECK(b.run.max_production == 123.5);
    CHECK(b.run.target_error == 0.02);

    CHECK(error_of(with("/run/target_error", -0.1)) == "run.target_error: -0.1 must be >= 0 (0: off)");
    CHECK(error_of(with("/run/target_error", "1%")) == "run.target_error: \"1%\" is a string, expected a number");
    j["run"]["max_production"] = 49;
    CHECK(error_of(j) == "run.max_production: 49 is shorter than run.production (50)");
    j["run"]["max_production"] = -1;
    CHECK(error_of(j) == "run.max_production: -1 must be > 0");
    CHECK(error_of(with("/run/max_production", 900)) ==
          "run.max_production: 900 is given but run.target_error is 0 (off): the cap applies to adaptive production "
          "only; set run.target_error > 0 or remove it");
    json zero = with("/run/max_production", 900);
    zero["run"]["target_error"] = 0;
    CHECK(error_of(zero).starts_with("run.max_production: 900 is given but run.target_error is 0 (off)"));
}

TEST_CASE("config: describe_changes lists what differs, one line per key") {
    json j = minimal();
    j["grid"]["pressure"] = {1, 10};
    const auto before = parse_config(j).resolved;
    j["grid"]["pressure"] = {1, 10, 100};
    j["scene"]["restitution"] = 0.8;
    j["grid"]["frequency"] = json{{"logspace", {0.01, 10, 16}}};
    j["grid"]["amplitude"] = {0.5};
    const auto after = parse_config(j).resolved;
    const std::vector<std::string> expected = {
        "grid.amplitude: [0] -> [0.5]",
        R"(grid.frequency: [0] -> {"logspace": [0.01, 10, 16]})",
        "grid.pressure: [1, 10] -> [1, 10, 100]",
        "scene.restitution: 0.9 -> 0.8",
    };
    CHECK(vibroshear::describe_changes(before, after) == expected);
    CHECK(vibroshear::describe_changes(before, before).empty());
    json older = before;
    older["run"].erase("histogram_bins");
    older["run"]["window"] = 3;
    const std::vector<std::string> added = {"run.window: 3 -> (absent)", "run.histogram_bins: (absent) -> 60"};
    CHECK(vibroshear::describe_changes(older, before) == added);
}

TEST_CASE("config: load_config names the file, and the line and column of broken JSON") {
    const auto broken = temp_file("broken.json", "{\n  \"seed\": 1,\n  \"grid\": }\n");
    const std::string e = load_error(broken);
    CHECK(e.starts_with(broken.string() + ":3:11: invalid JSON: "));
    CHECK(e.find("[json.exception") == std::string::npos);
    const auto truncated = temp_file("truncated.json", "{\"seed\": 1,\n\"grid\": {");
    CHECK(load_error(truncated).starts_with(truncated.string() + ":2:10: invalid JSON: "));
    const auto empty = temp_file("empty.json", "");
    CHECK(load_error(empty).starts_with(empty.string() + ":1:1: invalid JSON: "));

    const auto bad = temp_file("bad.json", R"({"grid": {"pressure": [1], "frequency": [0], "amplitude": [0]},
                                              "scene": {"restitution": 1.5}})");
    CHECK(load_error(bad) == bad.string() + ": scene.restitution: 1.5 is outside (0, 1]");
    const auto dup = temp_file("dup.json", R"({"grid": {"pressure": [1], "frequency": [0], "amplitude": [0]},
                                              "scene": {"friction": 0, "friction": 0.5}})");
    CHECK(load_error(dup) == dup.string() + ": duplicate key \"scene.friction\"");
    const auto missing = std::filesystem::temp_directory_path() / "vibroshear_test_config_does_not_exist.json";
    CHECK(load_error(missing) == missing.string() + ": cannot open the config: No such file or directory");
    const auto good = temp_file("good.json", minimal().dump());
    CHECK(vibroshear::load_config(good).scene.particles == 3150);
    for (const auto& p : {broken, truncated, empty, bad, dup, good}) std::filesystem::remove(p);
}

TEST_CASE("config: every file in configs/ loads, with the grids it documents") {
    const std::filesystem::path dir = std::filesystem::path(VIBROSHEAR_SOURCE_DIR) / "configs";
    int loaded = 0;
    for (const auto& entry : std::filesystem::directory_iterator(dir)) {
        if (entry.path().extension() != ".json") continue;
        CAPTURE(entry.path().string());
        CHECK_NOTHROW(vibroshear::load_config(entry.path()));
        ++loaded;
    }
    CHECK(loaded >= 3);
    const auto tiny = vibroshear::load_config(dir / "tiny.json");
    CHECK(vibroshear::expand_grid(tiny).size() == 6);
    CHECK(tiny.scene.particles == 150);
    CHECK(tiny.bootstrap.resamples == 200);
    CHECK(vibroshear::expand_grid(vibroshear::load_config(dir / "quick.json")).size() == 2 * (4 * 2 + 1));
    const auto paper = vibroshear::load_config(dir / "paper.json");
    // the study's five pressures (docs/model.md §5), each f = 0 reference run 4 times
    CHECK(vibroshear::expand_grid(paper).size() == 5 * (16 * 5 + 4));
    CHECK(paper.pressure.values == std::vector<double>{1, 5, 10, 50, 100});
    // The paper's sweep is the study's: every scene, run and bootstrap setting at the study's
    // default, but for the stiffness: auto, from the study's 1e4 p d up where the vibration
    // needs it (the p = 1 corners would overlap by 0.9 d and fail at 1e4); and mu0 from 4
    // runs of each reference.
    auto defaults = parse_config(minimal()).resolved;
    CHECK(paper.resolved["scene"]["stiffness"] == "auto");
    CHECK(paper.scene.stiffness == 1e4);
    CHECK(paper.replicas == 1);
    CHECK(paper.reference_replicas == 4);
    defaults["scene"]["stiffness"] = "auto";
    defaults["scene"]["overlap_model"] = "calibrated";  // auto's defaults
    defaults["scene"]["overlap_margin"] = vibroshear::default_overlap_margin;
    defaults["run"]["reference_replicas"] = 4;
    for (const char* key : {"scene", "run", "bootstrap", "analysis", "output", "seed"}) {
        CAPTURE(key);
        CHECK(paper.resolved[key] == defaults[key]);
    }
    // paper_fast.json: the same grid and everything else, but dt = t_c/20 (README "What
    // accuracy costs in time": the cheapest time step within the observables' errors).
    const auto fast = vibroshear::load_config(dir / "paper_fast.json");
    CHECK(fast.scene.dt_fraction == 0.05);
    auto fast_resolved = fast.resolved;
    fast_resolved["scene"]["dt_fraction"] = paper.resolved["scene"]["dt_fraction"];
    CHECK(fast_resolved == paper.resolved);
}

namespace {
// Checks that every key of the resolved config is in the schema with the parser's default.
void compare_defaults(const json& schema, const json& resolved, const std::string& path, int& compared) {
    const json& props = schema.at("properties");
    for (const auto& [key, value] : resolved.items()) {
        const std::string where = path.empty() ? key : path + "." + key;
        CAPTURE(where);
        REQUIRE(props.contains(key));
        const json& sub = props[key];
        if (where == "grid") continue;  // required, no default
        if (value.is_object()) {
            compare_defaults(sub, value, where, compared);
        } else {
            REQUIRE(sub.contains("default"));
            CHECK(sub["default"] == value);
            ++compared;
        }
    }
    for (const auto& [key, sub] : props.items()) {
        CAPTURE(key);
        // adaptive production resolves only when on (see below)
        if (path == "run" && (key == "target_error" || key == "max_production")) continue;
        if (path == "output" && key == "energy") continue;  // likewise the energy account
        // and the keys that resolve only away from their defaults (the start, the branch
        // rule, the period batches) or with auto stiffness (the overlap model)
        if (path == "run" && key == "start") continue;
        if (path == "analysis" && (key == "bistable_gap" || key == "bistable_sigmas")) continue;
        if (path == "bootstrap" && key == "period_batches") continue;
        if (path == "scene" && (key == "overlap_model" || key == "overlap_margin")) continue;
        if (path == "grid") continue;
        CHECK(resolved.contains(key));
    }
}
}  // namespace

TEST_CASE("config: the schema's keys and defaults are the parser's") {
    std::ifstream in(std::filesystem::path(VIBROSHEAR_SOURCE_DIR) / "results_schema" / "config.schema.json");
    REQUIRE(in);
    const json schema = json::parse(in);
    int compared = 0;
    compare_defaults(schema, parse_config(minimal()).resolved, "", compared);
    CHECK(compared == 32);  // 14 scene (with max_overlap, tangential_stiffness, contact_law, dispersity's 2) + 7 run (with replicas, reference_replicas) + seed + 2 bootstrap + 6 analysis + 2 output
    // Adaptive production, resolved only when on: target_error's default is off, the cap's
    // 4 x production.
    const json run = schema["properties"]["run"]["properties"];
    CHECK(run["target_error"]["default"] == 0);
    CHECK(parse_config(minimal()).run.target_error == 0);
    CHECK(parse_config(with("/run/target_error", 0.01)).resolved["run"]["max_production"] == run["max_production"]["default"]);
    CHECK(schema["required"] == json::array({"grid"}));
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
