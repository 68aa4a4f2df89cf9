// One sweep, one file however it is run: on 1 or 2 threads, killed with SIGKILL at random
// moments and resumed, resumed with a changed config (refused, saying what changed) or a
// grown one (every finished job reused bit for bit, only the new ones run).
#include <doctest/doctest.h>

#include <algorithm>
#include <cstdint>
#include <filesystem>
#include <map>
#include <string>

#include "sweep/io/h5.hpp"
#include "sweep/run/journal.hpp"

#include "cli_helpers.hpp"
#include "sweep_helpers.hpp"

namespace fs = std::filesystem;
using namespace vibroshear;

using namespace vibroshear::testing;
using namespace vibroshear::testing::sweep_tests;

TEST_CASE("1 thread and 2 threads give identical files (apart from timings)") {
    const fs::path dir = scratch("threads");
    const fs::path config = write_config(dir, [](nlohmann::json& j) { j["run"]["replicas"] = 2; });
    const Run one = run({"sweep", config.string(), "--out", (dir / "one.h5").string(), "--threads", "1"}, dir);
    const Run two = run({"sweep", config.string(), "--out", (dir / "two.h5").string(), "--threads", "2"}, dir);
    REQUIRE(one.status == 0);
    REQUIRE(two.status == 0);
    check_same(contents(dir / "one.h5"), contents(dir / "two.h5"));
}

TEST_CASE("frictional spheres: 1 thread and 2 threads give identical files (apart from timings)") {
    const fs::path dir = scratch("threads_friction");
    const fs::path config = write_config(dir, [](nlohmann::json& j) { j["scene"]["friction"] = 0.5; });
    const Run one = run({"sweep", config.string(), "--out", (dir / "one.h5").string(), "--threads", "1"}, dir);
    const Run two = run({"sweep", config.string(), "--out", (dir / "two.h5").string(), "--threads", "2"}, dir);
    REQUIRE(one.status == 0);
    REQUIRE(two.status == 0);
    check_same(contents(dir / "one.h5"), contents(dir / "two.h5"));
}

TEST_CASE("a sweep killed with SIGKILL at random moments resumes to exactly the uninterrupted results") {
    const fs::path dir = scratch("kill");
    // Longer jobs than tiny.json so that kills land inside jobs, between checkpoints.
    const fs::path config = write_config(dir, [](nlohmann::json& j) {
        j["run"]["production"] = 100;
        j["run"]["checkpoint_interval"] = 0.7;
    });
    const Run reference = run({"sweep", config.string(), "--out", (dir / "reference.h5").string()}, dir);
    REQUIRE(reference.status == 0);

    const fs::path out = dir / "killed.h5";
    const int kills = kill_at_random(config, out, dir, {"checkpoints"}, 3, 200);  // each inside a job
    // The kills landed inside jobs: checkpoints of unfinished jobs wait to be continued.
    int checkpoints = 0;
    for ([[maybe_unused]] const auto& e : fs::directory_iterator(fs::path(out.string() + ".journal") / "checkpoints"))
        ++checkpoints;
    CHECK(checkpoints >= 1);
    const Run resumed = run({"sweep", config.string(), "--out", out.string()}, dir);
    CAPTURE(resumed.err);
    REQUIRE(resumed.status == 0);
    CHECK(kills >= 1);
    check_same(contents(dir / "reference.h5"), contents(out));
}

TEST_CASE("a resume with a changed config is refused, saying what changed") {
    const fs::path dir = scratch("changed");
    const fs::path out = dir / "s.h5";
    const fs::path config = write_config(dir, [](nlohmann::json&) {});
    REQUIRE(run({"sweep", config.string(), "--out", out.string()}, dir).status == 0);
    // A change that alters the jobs already run: refused, every changed key with its values.
    write_config(dir, [](nlohmann::json& j) {
        j["grid"]["pressure"] = {1, 4, 8};
        j["scene"]["restitution"] = 0.8;
    });
    const Run r = run({"sweep", config.string(), "--out", out.string()}, dir);
    CAPTURE(r.err);
    CHECK(r.status == 1);
    CHECK(r.err.find("differs from the one it was started with") != std::string::npos);
    CHECK(r.err.find("grid.pressure: [1, 4] -> [1, 4, 8]") != std::string::npos);
    CHECK(r.err.find("scene.restitution: 0.9 -> 0.8") != std::string::npos);
    CHECK(r.err.find("a change of any other key alters the jobs already run") != std::string::npos);
    // A grid that drops finished points: refused, naming them.
    write_config(dir, [](nlohmann::json& j) { j["grid"]["amplitude"] = {1}; });
    const Run shrunk = run({"sweep", config.string(), "--out", out.string()}, dir);
    CAPTURE(shrunk.err);
    CHECK(shrunk.status == 1);
    CHECK(shrunk.err.find("grid.amplitude: [0.5, 1] -> [1]") != std::string::npos);
    CHECK(shrunk.err.find("the new grid lacks 2 job(s) of the old one: p=1 f=0.5 A=0.5; p=4 f=0.5 A=0.5") !=
          std::string::npos);
}

TEST_CASE("a sweep begun with the calibrated model resumes once its config names it, and the refusal says so") {
    const fs::path dir = scratch("overlap_model_default");
    const fs::path out = dir / "s.h5";
    const auto config = [&dir](bool named) {
        return write_config(dir, [named](nlohmann::json& j) {
            j["scene"]["stiffness"] = "auto";
            if (named) j["scene"]["overlap_model"] = "calibrated";
            j["grid"]["pressure"] = {1};
            j["grid"]["amplitude"] = {1};
        });
    };
    REQUIRE(run({"sweep", config(true).string(), "--out", out.string(), "--progress", "never"}, dir).status == 0);
    const auto before = contents(out);
    // The same config without the key now means calibrated_flow (the default): refused, with the fix.
    const Run r = run({"sweep", config(false).string(), "--out", out.string()}, dir);
    CAPTURE(r.err);
    CHECK(r.status == 1);
    CHECK(r.err.find("scene.overlap_model: \"calibrated\" -> \"calibrated_flow\"") != std::string::npos);
    CHECK(r.err.find("add \"overlap_model\": \"calibrated\" to the config's scene to resume the sweep as it ran") !=
          std::string::npos);
    check_same(before, contents(out));  // nothing lost
    // Named, it resumes as it ran: nothing to run, the same file.
    const Run again = run({"sweep", config(true).string(), "--out", out.string()}, dir);
    CAPTURE(again.err);
    CHECK(again.status == 0);
    check_same(before, contents(out));
}

TEST_CASE("a sweep grows: an added frequency reuses every finished job bit for bit and runs only the new ones") {
    const fs::path dir = scratch("grow");
    const fs::path out = dir / "grown.h5";
    const fs::path small = write_config(dir, [](nlohmann::json&) {}, "small.json");
    const fs::path big = write_config(dir, [](nlohmann::json& j) { j["grid"]["frequency"] = {0.5, 1}; }, "big.json");
    REQUIRE(run({"sweep", small.string(), "--out", out.string()}, dir).status == 0);
    // The records of the small sweep, byte for byte.
    std::map<std::string, std::string> records;
    for (const auto& e : fs::directory_iterator(journal_folder(out) / "jobs"))
        records[e.path().filename().string()] = slurp(e.path());
    REQUIRE(records.size() == 6);  // 2 pressures x (reference + 2 amplitudes)
    const Run grown = run({"sweep", big.string(), "--out", out.string()}, dir);
    CAPTURE(grown.err);
    REQUIRE(grown.status == 0);
    CHECK(grown.err.find("config changes that keep every finished job (grid.frequency: [0.5] -> [0.5, 1]): 6 finished jobs reused, 4 jobs to run") !=
          std::string::npos);
    CHECK(grown.err.find("10 of 10 jobs finished (6 from an earlier run)") != std::string::npos);
    for (const auto& [name, bytes] : records) {
        CAPTURE(name);
        CHECK(slurp(journal_folder(out) / "jobs" / name) == bytes);  // not run again
    }
    // The grown file is the one a fresh run of the bigger config writes.
    REQUIRE(run({"sweep", big.string(), "--out", (dir / "fresh.h5").string()}, dir).status == 0);
    check_same(contents(dir / "fresh.h5"), contents(out));
    // The same command again: nothing changes, nothing runs.
    const Run again = run({"sweep", big.string(), "--out", out.string()}, dir);
    CHECK(again.status == 0);
    CHECK(again.err.find("config changes") == std::string::npos);
}

TEST_CASE("output.time_series may change on resume: the file is rebuilt with or without the series, nothing runs") {
    const fs::path dir = scratch("series_toggle");
    const fs::path out = dir / "toggled.h5";
    const fs::path with = write_config(dir, [](nlohmann::json& j) { j["output"]["time_series"] = true; }, "with.json");
    const fs::path without =
        write_config(dir, [](nlohmann::json& j) { j["output"]["time_series"] = false; }, "without.json");
    REQUIRE(run({"sweep", with.string(), "--out", out.string()}, dir).status == 0);
    const auto full = contents(out);
    const Run small = run({"sweep", without.string(), "--out", out.string()}, dir);
    CAPTURE(small.err);
    REQUIRE(small.status == 0);
    CHECK(small.err.find("config changes that keep every finished job (output.time_series: true -> false): 6 "
                         "finished jobs reused, 0 jobs to run") != std::string::npos);
    const auto without_series = contents(out);
    CHECK(std::none_of(without_series.begin(), without_series.end(),
                       [](const auto& kv) { return kv.first.rfind("/jobs/series/", 0) == 0; }));
    // The small file is what a fresh run without series writes, and every table of the full one.
    REQUIRE(run({"sweep", without.string(), "--out", (dir / "fresh.h5").string()}, dir).status == 0);
    check_same(contents(dir / "fresh.h5"), without_series);
    for (const auto& [k, v] : without_series) {
        CAPTURE(k);
        CHECK(full.at(k) == v);
    }
    // And back: the series return from the records, bit for bit.
    REQUIRE(run({"sweep", with.string(), "--out", out.string()}, dir).status == 0);
    check_same(full, contents(out));
}

TEST_CASE("a sweep grows by run.reference_replicas: every finished job reused, only the added references run") {
    const fs::path dir = scratch("grow_reference");
    const fs::path out = dir / "grown.h5";
    const fs::path small = write_config(dir, [](nlohmann::json&) {}, "small.json");
    const fs::path big = write_config(dir, [](nlohmann::json& j) { j["run"]["reference_replicas"] = 3; }, "big.json");
    REQUIRE(run({"sweep", small.string(), "--out", out.string()}, dir).status == 0);
    const Run grown = run({"sweep", big.string(), "--out", out.string()}, dir);
    CAPTURE(grown.err);
    REQUIRE(grown.status == 0);
    CHECK(grown.err.find("(run.reference_replicas: 1 -> 3): 6 finished jobs reused, 4 jobs to run") != std::string::npos);
    REQUIRE(run({"sweep", big.string(), "--out", (dir / "fresh.h5").string()}, dir).status == 0);
    check_same(contents(dir / "fresh.h5"), contents(out));
    // Each pressure's reference point has its 3 replicas in /points.
    const h5::File f = h5::File::open_read(out);
    const h5::Group points = f.open_group("points");
    const auto n = points.open_dataset("n_replicas").read<std::int64_t>();
    const auto freq = points.open_dataset("f").read<double>();
    REQUIRE(n.size() == freq.size());
    for (std::size_t k = 0; k < n.size(); ++k) CHECK(n[k] == (freq[k] == 0.0 ? 3 : 1));
}
