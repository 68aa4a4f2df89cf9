// The config's keys: defaults, every key read, every kind of error and its message
// (unknown keys, wrong types, values out of range, scenes the engine refuses), friction,
// the contact law, size dispersity, adaptive production.
#include <doctest/doctest.h>

#include <cmath>
#include <cstdint>
#include <limits>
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
