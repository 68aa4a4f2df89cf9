// The config as a document: to_json and parse_config round trip, describe_changes,
// load_config's errors naming the file (and the line and column of broken JSON), every
// file in configs/, the schema's keys and defaults against the parser's.
#include <doctest/doctest.h>

#include <filesystem>
#include <fstream>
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

namespace {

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

TEST_CASE("config: every sweep config under results/ loads (the runs the docs cite)") {
    // The JSON files there that are sweep configs (a "grid" section); the others are the
    // tools' outputs (a CSV's column descriptions, ...). A journal kept beside a results
    // file (OUT.h5.journal/config.json) is the sweep's own record, with its "shard", read
    // by the sweep that resumes it, not a config to load.
    const std::filesystem::path dir = std::filesystem::path(VIBROSHEAR_SOURCE_DIR) / "results";
    int loaded = 0;
    for (const auto& entry : std::filesystem::recursive_directory_iterator(dir)) {
        if (entry.path().extension() != ".json") continue;
        if (entry.path().parent_path().extension() == ".journal") continue;
        std::ifstream in(entry.path());
        const nlohmann::json j = nlohmann::json::parse(in, nullptr, false);
        if (!j.is_object() || !j.contains("grid")) continue;
        CAPTURE(entry.path().string());
        CHECK_NOTHROW(vibroshear::load_config(entry.path()));
        ++loaded;
    }
    CHECK(loaded >= 20);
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
    defaults["scene"]["overlap_model"] = "calibrated_flow";  // auto's defaults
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
