// Faults a new user meets (docs/reliability.md) in what a sweep is given, each
// reproduced: step counts that overflow, two sweeps at once on a new --out, keys wrongly
// blamed, -0.0, placements that fail, a results path that is a directory or in no
// folder, a journal whose config is damaged.
#include <doctest/doctest.h>

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <regex>
#include <string>
#include <vector>

#include "sweep/config/config.hpp"
#include "sweep/plan/grid.hpp"
#include "sweep/run/journal.hpp"
#include "sweep/run/sweep.hpp"

#include "cli_helpers.hpp"
#include "fault_helpers.hpp"

namespace fs = std::filesystem;
using namespace vibroshear;
using nlohmann::json;
using namespace vibroshear::testing;
using namespace vibroshear::testing::fault_tests;

// ---- 4. step counts that do not fit ----

TEST_CASE("fault 4: run lengths and scenes whose step count does not fit are refused, naming the key") {
    const json base = tiny();
    const std::string production = config_error(with(base, "/run/production", 9223372036854775808.0));
    CHECK(production.starts_with("run.production: 9.22337e+18 d/V is "));
    CHECK(production.find("more than the limit of 1e+15") != std::string::npos);
    CHECK(config_error(with(base, "/run/transient", 1e308)).starts_with("run.transient: 1e+308 d/V is "));
    CHECK(config_error(with(base, "/run/checkpoint_interval", 1e300)).starts_with("run.checkpoint_interval: 1e+300"));
    json adaptive = with(base, "/run/target_error", 0.01);
    CHECK(config_error(with(adaptive, "/run/max_production", 1e20)).starts_with("run.max_production: 1e+20 d/V is "));
    const std::string stiff = config_error(with(base, "/scene/stiffness", 1e300));
    CHECK(stiff.starts_with("scene.stiffness: 1e+300 gives a time step dt = "));
    CHECK(config_error(with(base, "/grid/pressure", json{1, 1e300})).starts_with("grid.pressure: 1e+300 gives a time step"));
    // Long but sane runs pass, and their cost is positive.
    const SweepConfig ok = parse_config(with(base, "/run/production", 1e9));
    for (const JobSpec& j : expand_grid(ok)) CHECK(job_cost(j) > 0);
    // check never prints a negative cost: the largest accepted length
    const fs::path dir = scratch("steps");
    const fs::path config = write_config(dir, [](json& j) { j["run"]["production"] = 4e11; });
    const Run r = run({"check", config.string()}, dir);
    CAPTURE(r.err);
    CHECK(r.status == 0);
    CHECK_FALSE(std::regex_search(r.err, std::regex("(^|[ (])-[0-9]")));  // no negative number
    const Run refused = run({"check", write_config(dir, [](json& j) { j["run"]["production"] = 9.3e18; }).string()}, dir);
    CHECK(refused.status == 1);
    CHECK(refused.err.find("run.production: 9.3e+18 d/V is ") != std::string::npos);
}

// ---- 5. two sweeps at once on a new --out ----

TEST_CASE("fault 5: the journal's lock is taken before config.json is written") {
    const fs::path dir = scratch("lock");
    const fs::path out = dir / "s.h5";
    const SweepConfig a = parse_config(tiny());
    const SweepConfig b = parse_config(with(tiny(), "/grid/pressure", json{1, 8}));
    {
        Journal first(out, a);
        CHECK_THROWS_WITH(Journal(out, b), doctest::Contains("another vibroshear sweep is running on"));
        CHECK(json::parse(std::ifstream(journal_folder(out) / "config.json")) == a.resolved);
    }
    // Two processes started at the same instant on a new --out with different configs:
    // one runs, the other is told another sweep is running, and the journal keeps the
    // runner's config.
    const fs::path out2 = dir / "race.h5";
    const fs::path ca = write_config(dir, [](json& j) { j["run"]["production"] = 40; }, "a.json");
    const fs::path cb = write_config(dir, [](json& j) {
        j["run"]["production"] = 40;
        j["grid"]["pressure"] = {1, 8};
    }, "b.json");
    const pid_t pa = spawn({"sweep", ca.string(), "--out", out2.string()}, dir / "a.txt");
    const pid_t pb = spawn({"sweep", cb.string(), "--out", out2.string()}, dir / "b.txt");
    const int sa = wait_for(pa), sb = wait_for(pb);
    CAPTURE(slurp(dir / "a.txt"));
    CAPTURE(slurp(dir / "b.txt"));
    REQUIRE(((sa == 0 && sb == 1) || (sa == 1 && sb == 0)));
    const std::string loser = slurp(sa == 1 ? dir / "a.txt" : dir / "b.txt");
    const bool told = loser.find("another vibroshear sweep is running on") != std::string::npos ||
                      loser.find("differs from the one it was started with") != std::string::npos;  // started after the end
    CHECK(told);
    const SweepConfig winner = load_config(sa == 0 ? ca : cb);
    CHECK(json::parse(std::ifstream(journal_folder(out2) / "config.json")) == winner.resolved);
}

// ---- 6. the right key blamed ----

TEST_CASE("fault 6: the key at fault is named, with readable numbers") {
    const json base = tiny();
    const std::string soft = config_error(with(base, "/scene/stiffness", 1e-300));
    CAPTURE(soft);
    CHECK(soft.starts_with("scene.stiffness: 1e-300 gives a time step dt = "));
    CHECK_FALSE(std::regex_search(soft, std::regex("[0-9]{12}")));  // no 150-digit numbers
    CHECK(config_error(with(base, "/scene/particles", -1e308)) == "scene.particles: -1e+308 must be >= 1");
    CHECK(config_error(with(base, "/scene/particles", -5)) == "scene.particles: -5 must be >= 1");
    const std::string one = config_error(with(base, "/scene/particles", 1));
    CHECK(one.starts_with("scene.particles: 1 is too few for a 6 x 6 box: the layer would be "));
    CHECK(one.find("use at least 77 particles") != std::string::npos);
    CHECK(config_error(with(base, "/scene/particles", 76)).starts_with("scene.particles: 76 is too few"));
    CHECK(config_error(with(base, "/scene/particles", 77)).empty());
}

// ---- 7. -0.0 ----

TEST_CASE("fault 7: -0.0 and 0.0 give one job identity - other values' identities are unchanged") {
    SceneParams s;
    RunParams r;
    const std::uint64_t id = job_identity(s, r, 1);
    s.friction = -0.0;
    CHECK(job_identity(s, r, 1) == id);
    s.gravity = -0.0;
    CHECK(job_identity(s, r, 1) == id);
    CHECK(job_canonical_text(s, r, 1).find("-0\n") == std::string::npos);
    const auto a = expand_grid(parse_config(with(tiny(), "/scene/friction", json::parse("-0.0"))));
    const auto b = expand_grid(parse_config(with(tiny(), "/scene/friction", 0.0)));
    REQUIRE(a.size() == b.size());
    for (std::size_t k = 0; k < a.size(); ++k) CHECK(a[k].id == b[k].id);
}

// ---- 8. placements that fail ----

TEST_CASE("fault 8: check runs every job's random placement and refuses a config where one fails") {
    const fs::path dir = scratch("placement");
    // At initial_packing 0.35, 150 spheres in a 6 x 6 box fail to place for most seeds.
    const fs::path bad = write_config(dir, [](json& j) { j["scene"]["initial_packing"] = 0.35; }, "bad.json");
    const auto problems = check_placements(expand_grid(load_config(bad)));
    CHECK(!problems.empty());
    const Run r = run({"check", bad.string()}, dir);
    CAPTURE(r.err);
    CHECK(r.status == 1);
    CHECK(r.err.find("scene.initial_packing: 0.35") != std::string::npos);
    CHECK(r.err.find("could place only") != std::string::npos);
    const fs::path good = write_config(dir, [](json&) {}, "good.json");
    CHECK(check_placements(expand_grid(load_config(good))).empty());
    CHECK(run({"check", good.string()}, dir).status == 0);
}

// ---- 9. a results path that is a directory ----

TEST_CASE("fault 9: a results path that is a directory, or in no folder, is refused before anything runs") {
    const fs::path dir = scratch("out_path");
    const fs::path config = write_config(dir, [](json&) {});
    const fs::path folder = dir / "a_folder";
    fs::create_directories(folder);
    const Run r = run({"sweep", config.string(), "--out", folder.string()}, dir);
    CHECK(r.status == 1);
    CHECK(r.err.find("--out " + folder.string() + " is a directory") != std::string::npos);
    CHECK_FALSE(fs::exists(journal_folder(folder)));
    const Run missing = run({"sweep", config.string(), "--out", (dir / "no" / "s.h5").string()}, dir);
    CHECK(missing.status == 1);
    CHECK(missing.err.find("its folder " + (dir / "no").string() + " does not exist") != std::string::npos);
    std::ofstream(dir / "file") << "x";
    const Run in_file = run({"sweep", config.string(), "--out", (dir / "file" / "s.h5").string()}, dir);
    CHECK(in_file.status == 1);
    CHECK(in_file.err.find((dir / "file").string() + " is not a folder") != std::string::npos);
}

TEST_CASE("fault 9: a journal whose config.json is damaged is named by every command that reads it, and left as it is") {
    const fs::path dir = scratch("damaged_config");
    const fs::path config = write_config(dir, [](json&) {});
    const fs::path out = dir / "s.h5";
    fs::create_directories(journal_folder(out));
    const fs::path file = journal_folder(out) / "config.json";
    std::ofstream(file) << "{\"grid\": [1, ";
    std::ofstream(out) << "results";
    const std::string said = "the journal's config " + file.string() + " is unreadable";
    for (const std::vector<std::string>& args :
         {std::vector<std::string>{"sweep", config.string(), "--out", out.string()},
          std::vector<std::string>{"status", out.string()},
          std::vector<std::string>{"merge", (dir / "m.h5").string(), out.string()},
          std::vector<std::string>{"rewindow", out.string(), "--window", "1", "--out", (dir / "r.h5").string()}}) {
        CAPTURE(args.front());
        const Run r = run(args, dir);
        CHECK(r.status == 1);
        CHECK(r.err.find(said) != std::string::npos);
    }
    CHECK(slurp(file) == "{\"grid\": [1, ");
    CHECK(slurp(out) == "results");
    CHECK_FALSE(fs::exists(dir / "m.h5"));
    CHECK_FALSE(fs::exists(dir / "r.h5"));
    CHECK(read_journal_config(dir / "nowhere") == std::nullopt);
}
