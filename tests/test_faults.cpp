// Faults a new user meets (docs/reliability.md), each reproduced: altered and truncated
// job records, foreign checkpoints, I/O errors, step counts that overflow, two sweeps at
// once, keys wrongly blamed, -0.0, placements that fail, a results path that is a
// directory, Ctrl-C, command-line mistakes.
// docs/reliability.md lists them with what happens now and the test that shows it.
#include <doctest/doctest.h>

#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <regex>
#include <sstream>
#include <thread>

#include <hdf5.h>

#include "sweep/config/config.hpp"
#include "sweep/plan/grid.hpp"
#include "sweep/io/h5.hpp"
#include "sweep/io/job_record.hpp"
#include "sweep/run/job_runner.hpp"
#include "sweep/run/journal.hpp"
#include "sweep/run/sweep.hpp"

#include "cli_helpers.hpp"

namespace fs = std::filesystem;
using namespace vibroshear;
using nlohmann::json;
using namespace vibroshear::testing;

namespace {

fs::path scratch(const std::string& name) { return scratch_folder("faults_" + name); }

json tiny() { return json::parse(std::ifstream(source_dir / "configs" / "tiny.json")); }

std::string config_error(const json& j) {
    try {
        parse_config(j);
    } catch (const ConfigError& e) {
        return e.what();
    }
    return "";
}

json with(json j, const std::string& pointer, const json& value) {
    j[json::json_pointer(pointer)] = value;
    return j;
}

std::vector<fs::path> files_in(const fs::path& dir) {
    std::vector<fs::path> out;
    std::error_code ec;
    for (const auto& e : fs::directory_iterator(dir, ec)) out.push_back(e.path());
    std::sort(out.begin(), out.end());
    return out;
}

// No temporary and no empty file anywhere in a journal or next to the results file.
void check_no_debris(const fs::path& out) {
    for (const auto& e : fs::recursive_directory_iterator(journal_folder(out))) {
        CAPTURE(e.path());
        if (!e.is_regular_file()) continue;
        CHECK(e.path().extension() != ".tmp");
        if (e.path().filename() != "lock") CHECK(fs::file_size(e.path()) > 0);
    }
    CHECK_FALSE(fs::exists(out.string() + ".tmp"));
}

// A reference run of a config, once per test binary run.
const std::map<std::string, std::string>& reference_of(const fs::path& config, const fs::path& dir) {
    static std::map<std::string, std::map<std::string, std::string>> cache;
    const std::string key = slurp(config);
    auto it = cache.find(key);
    if (it == cache.end()) {
        const fs::path out = dir / "reference.h5";
        const Run r = run({"sweep", config.string(), "--out", out.string()}, dir);
        REQUIRE(r.status == 0);
        it = cache.emplace(key, contents(out)).first;
    }
    return it->second;
}

void write_double_attribute(const fs::path& file, const char* name, double value) {
    h5::Handle f(H5Fopen(file.c_str(), H5F_ACC_RDWR, H5P_DEFAULT), H5Fclose);
    REQUIRE(f.valid());
    h5::Handle a(H5Aopen(f.get(), name, H5P_DEFAULT), H5Aclose);
    REQUIRE(a.valid());
    REQUIRE(H5Awrite(a.get(), H5T_NATIVE_DOUBLE, &value) >= 0);
}

// Flips the lowest bit of the first element of a double dataset.
void flip_first_value(const fs::path& file, const char* dataset) {
    h5::Handle f(H5Fopen(file.c_str(), H5F_ACC_RDWR, H5P_DEFAULT), H5Fclose);
    REQUIRE(f.valid());
    h5::Handle d(H5Dopen2(f.get(), dataset, H5P_DEFAULT), H5Dclose);
    REQUIRE(d.valid());
    h5::Handle space(H5Dget_space(d.get()), H5Sclose);
    std::vector<double> v(static_cast<std::size_t>(H5Sget_simple_extent_npoints(space.get())));
    REQUIRE(!v.empty());
    REQUIRE(H5Dread(d.get(), H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data()) >= 0);
    v[0] = std::nextafter(v[0], 1e300);
    REQUIRE(H5Dwrite(d.get(), H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data()) >= 0);
}

JobOutcome sample_outcome() {
    SweepConfig c = parse_config(tiny());
    JobOutcome o;
    o.spec = expand_grid(c).at(1);
    o.steps = 1234;
    o.dt = 1e-3;
    o.production_stop = "window";
    for (int k = 0; k < 4; ++k)
        for (auto* v : {&o.series.t, &o.series.H, &o.series.mu, &o.series.Fz_top, &o.series.Fz_bottom,
                        &o.series.power, &o.series.max_overlap})
            v->push_back(0.25 * (k + 1));
    return o;
}

}  // namespace

// ---- 1. job records: checksum and identity ----

TEST_CASE("fault 1: a job record altered by a byte of mu or t, or of an attribute, is refused by its checksum") {
    const fs::path dir = scratch("record_checksum");
    const JobOutcome o = sample_outcome();
    const fs::path path = dir / "r.h5";
    write_job_record(path, o);
    CHECK(read_job_record(path).series.mu == o.series.mu);
    for (const char* dataset : {"/series/mu", "/series/t"}) {
        write_job_record(path, o);
        flip_first_value(path, dataset);
        CAPTURE(dataset);
        CHECK_THROWS_WITH(read_job_record(path), doctest::Contains("r.h5: checksum mismatch"));
    }
    write_job_record(path, o);
    write_double_attribute(path, "scene.pressure", 2.5);
    CHECK_THROWS_WITH(read_job_record(path), doctest::Contains("checksum mismatch"));
    // A truncated record is refused by name, not trusted.
    write_job_record(path, o);
    fs::resize_file(path, fs::file_size(path) / 2);
    CHECK_THROWS_WITH(read_job_record(path), doctest::Contains("r.h5"));
    // A record from before the checksum (no attribute) is read as it is.
    write_job_record(path, o);
    {
        h5::Handle f(H5Fopen(path.c_str(), H5F_ACC_RDWR, H5P_DEFAULT), H5Fclose);
        REQUIRE(H5Adelete(f.get(), "checksum") >= 0);
    }
    CHECK(read_job_record(path).spec.id == o.spec.id);
}

TEST_CASE("fault 1: bad records in a journal are set aside with the reason, their jobs rerun, the file as if never damaged") {
    const fs::path dir = scratch("record_journal");
    const fs::path config = write_config(dir, [](json&) {});
    const auto& reference = reference_of(config, dir);
    const fs::path out = dir / "s.h5";
    REQUIRE(run({"sweep", config.string(), "--out", out.string()}, dir).status == 0);
    const fs::path jobs = journal_folder(out) / "jobs";
    const auto records = files_in(jobs);
    REQUIRE(records.size() == 6);
    flip_first_value(records[0], "/series/mu");                  // a byte of mu
    fs::resize_file(records[1], fs::file_size(records[1]) / 3);   // truncated
    {                                                             // another state point, checksum made to match
        JobOutcome o = read_job_record(records[2]);
        o.spec.scene.pressure = 2.0;
        write_job_record(records[2], o);
    }
    {  // a record from before the checksum, unaltered: still trusted (its identity holds)
        h5::Handle f(H5Fopen(records[3].c_str(), H5F_ACC_RDWR, H5P_DEFAULT), H5Fclose);
        REQUIRE(H5Adelete(f.get(), "checksum") >= 0);
    }
    {  // the same from before the checksum, with its pressure changed: refused by its identity
        h5::Handle f(H5Fopen(records[4].c_str(), H5F_ACC_RDWR, H5P_DEFAULT), H5Fclose);
        REQUIRE(H5Adelete(f.get(), "checksum") >= 0);
    }
    write_double_attribute(records[4], "scene.pressure", 3.0);
    const Run r = run({"sweep", config.string(), "--out", out.string()}, dir);
    CAPTURE(r.err);
    REQUIRE(r.status == 0);
    CHECK(r.err.find("6 of 6 jobs finished (2 from an earlier run)") != std::string::npos);
    for (int k : {0, 1, 2, 4}) {
        CAPTURE(k);
        CHECK(r.err.find("set aside " + records[k].string() + ": job record not trusted (") != std::string::npos);
        CHECK(fs::exists(journal_folder(out) / "rejected" / records[k].filename()));
    }
    CHECK(r.err.find("checksum mismatch") != std::string::npos);
    CHECK(r.err.find("do not give its identity") != std::string::npos);
    CHECK(r.err.find(records[3].string()) == std::string::npos);
    check_same(reference, contents(out));
    check_no_debris(out);
    // Nothing is set aside on a normal resume.
    const Run again = run({"sweep", config.string(), "--out", out.string()}, dir);
    CHECK(again.status == 0);
    CHECK(again.err.find("set aside") == std::string::npos);
}

// ---- 2. checkpoints of another job or another N ----

TEST_CASE("fault 2: a checkpoint of another job, or of another N, is discarded and the job starts over") {
    const fs::path dir = scratch("checkpoint");
    const fs::path config = write_config(dir, [](json&) {});
    const auto& reference = reference_of(config, dir);
    const SweepConfig c = load_config(config);
    const auto jobs = expand_grid(c);
    // A real checkpoint of job 1, taken part way.
    std::optional<JobCheckpoint> taken;
    JobHooks hooks;
    hooks.checkpoint = [&taken](const JobCheckpoint& k) {
        if (!taken) taken = k;
    };
    REQUIRE(run_job(jobs[1], std::nullopt, hooks));
    REQUIRE(taken);
    CHECK(checkpoint_problem(jobs[1], *taken).empty());
    CHECK(checkpoint_problem(jobs[2], *taken).find("is the checkpoint of job " + id_hex(jobs[1].id) + ", not of " +
                                                   id_hex(jobs[2].id)) != std::string::npos);
    JobCheckpoint fewer = *taken;
    fewer.job_id = jobs[2].id;
    for (auto* v : {&fewer.state.x, &fewer.state.y, &fewer.state.z, &fewer.state.vx, &fewer.state.vy, &fewer.state.vz,
                    &fewer.state.fx, &fewer.state.fy, &fewer.state.fz})
        v->pop_back();
    CHECK(checkpoint_problem(jobs[2], fewer) == "it holds 149 spheres, the job has 150");

    // Copied over other jobs' checkpoints in a journal: set aside, the jobs start over,
    // nothing recorded as failed, and the results are those of an untouched sweep.
    const fs::path out = dir / "s.h5";
    {
        Journal journal(out, c);
        JobCheckpoint foreign = *taken;  // job 1's, under job 2's name
        write_checkpoint(journal.folder() / "checkpoints" / id_hex(jobs[2].id), foreign);
        JobCheckpoint short_one = fewer;  // job 3's id, 149 spheres
        short_one.job_id = jobs[3].id;
        write_checkpoint(journal.folder() / "checkpoints" / id_hex(jobs[3].id), short_one);
        std::ofstream(journal.folder() / "checkpoints" / id_hex(jobs[4].id)) << "not a checkpoint";
    }
    const Run r = run({"sweep", config.string(), "--out", out.string()}, dir);
    CAPTURE(r.err);
    REQUIRE(r.status == 0);
    CHECK(r.err.find("checkpoint not used (it is the checkpoint of job " + id_hex(jobs[1].id)) != std::string::npos);
    CHECK(r.err.find("checkpoint not used (it holds 149 spheres, the job has 150); the job starts over") !=
          std::string::npos);
    CHECK(r.err.find("not a vibroshear checkpoint") != std::string::npos);
    CHECK(r.err.find("the job starts over") != std::string::npos);
    CHECK(r.err.find("failed") == std::string::npos);
    CHECK(files_in(journal_folder(out) / "rejected").size() == 3);
    check_same(reference, contents(out));
}

// ---- 3. I/O errors ----

TEST_CASE("fault 3: a disk full under the records, the checkpoints or the results file, or a folder not writable, stops the sweep cleanly - it resumes once fixed") {
    const fs::path dir = scratch("io");
    const fs::path config = write_config(dir, [](json& j) { j["run"]["checkpoint_interval"] = 0.5; });
    const auto& reference = reference_of(config, dir);
    for (const auto& [where, error] : std::vector<std::pair<std::string, std::string>>{
             {"jobs/", "No space left on device"}, {"checkpoints/", "No space left on device"},
             {"s.h5.tmp", "No space left on device"}, {"jobs/:EACCES", "Permission denied"}}) {
        CAPTURE(where);
        const fs::path out = dir / "s.h5";
        fs::remove_all(journal_folder(out));
        fs::remove(out);
        // Test hook (sweep/io_error.hpp): writes whose path contains `where` fail with ENOSPC.
        const Run r = run({"sweep", config.string(), "--out", out.string(), "--threads", "2"}, dir,
                          "VIBROSHEAR_TEST_IO_FAULT=" + where);
        CAPTURE(r.err);
        CHECK(r.status == 4);
        CHECK(r.err.find("vibroshear: I/O error: cannot write ") != std::string::npos);
        CHECK(r.err.find(where.substr(0, where.find(':'))) != std::string::npos);
        CHECK(r.err.find(": " + error) != std::string::npos);
        CHECK(r.err.find("run the same command again to resume") != std::string::npos);
        CHECK(r.err.find("HDF5") == std::string::npos);  // no raw error stack
        CHECK(r.err.find("failed") == std::string::npos);
        check_no_debris(out);
        const Run resumed = run({"sweep", config.string(), "--out", out.string()}, dir);
        CAPTURE(resumed.err);
        REQUIRE(resumed.status == 0);
        CHECK(resumed.err.find("6 of 6 jobs finished") != std::string::npos);
        check_same(reference, contents(out));
    }
}

TEST_CASE("fault 3: a journal folder that cannot be written is refused at the start with its path and the OS error") {
    const fs::path dir = scratch("io_start");
    const fs::path config = write_config(dir, [](json&) {});
    const fs::path out = dir / "s.h5";
    REQUIRE(run({"sweep", config.string(), "--out", out.string()}, dir).status == 0);
    // jobs/ replaced by a file (works as root, who ignores permissions)
    const fs::path jobs = journal_folder(out) / "jobs";
    fs::rename(jobs, dir / "jobs.saved");
    std::ofstream(jobs) << "x";
    const Run r = run({"sweep", config.string(), "--out", out.string()}, dir);
    CAPTURE(r.err);
    CHECK(r.status == 4);
    CHECK(r.err.find("vibroshear: I/O error: ") != std::string::npos);
    CHECK(r.err.find(jobs.string()) != std::string::npos);
    fs::remove(jobs);
    fs::rename(dir / "jobs.saved", jobs);
    const Run resumed = run({"sweep", config.string(), "--out", out.string()}, dir);
    CHECK(resumed.status == 0);
    CHECK(resumed.err.find("6 of 6 jobs finished (6 from an earlier run)") != std::string::npos);
}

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

// ---- 10. Ctrl-C ----

TEST_CASE("fault 10: after Ctrl-C the last line counts the finished jobs - a second Ctrl-C stops at once") {
    const fs::path dir = scratch("interrupt");
    // Jobs of several seconds with no checkpoint before their end: one Ctrl-C would wait for it.
    const fs::path config = write_config(dir, [](json& j) {
        j["run"]["production"] = 800;
        j["run"]["checkpoint_interval"] = 2000;
    });
    const fs::path out = dir / "s.h5";
    const pid_t pid = spawn({"sweep", config.string(), "--out", out.string(), "--threads", "1"}, dir / "run.txt");
    // The handlers are in place once the journal exists (the config is parsed before it).
    for (int k = 0; k < 200 && !fs::exists(journal_folder(out) / "config.json"); ++k)
        std::this_thread::sleep_for(std::chrono::milliseconds(50));
    std::this_thread::sleep_for(std::chrono::milliseconds(500));
    ::kill(pid, SIGINT);
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
    const auto second = std::chrono::steady_clock::now();
    ::kill(pid, SIGINT);
    const int status = wait_for(pid);
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - second).count();
    const std::string err = slurp(dir / "run.txt");
    CAPTURE(err);
    CHECK(status == 3);
    CHECK(seconds < 3.0);
    const std::size_t recorded = files_in(journal_folder(out) / "jobs").size();
    CHECK(recorded < 6);
    CHECK(err.find("vibroshear: " + std::to_string(recorded) + " of 6 jobs finished") != std::string::npos);
    CHECK(err.find("interrupted: run the same command again to resume") != std::string::npos);
    CHECK(err.find("failed") == std::string::npos);
}

// ---- 11. command-line mistakes ----

TEST_CASE("fault 11: command-line mistakes exit with 1 and CLI11's message - ranges are readable - help works") {
    const fs::path dir = scratch("cli");
    for (const std::vector<std::string>& args :
         std::vector<std::vector<std::string>>{{}, {"frobnicate"}, {"sweep"}, {"sweep", "no_such.json", "--out", "x.h5"},
                                               {"bench", "--transient", "-1"}, {"bench", "--particles", "0"},
                                               {"sweep", "--threads", "-2"}, {"check", "--bogus"}}) {
        const Run r = run(args, dir);
        CAPTURE(r.err);
        CHECK(r.status == 1);
        CHECK_FALSE(std::regex_search(r.err, std::regex("[0-9]{20}")));
    }
    CHECK(run({"bench", "--transient", "-1"}, dir).err.find("--transient: Value -1 must be > 0") != std::string::npos);
    CHECK(run({"frobnicate"}, dir).err.find("unknown command \"frobnicate\"") != std::string::npos);
    CHECK(run({}, dir).err.find("Subcommands:") != std::string::npos);
    const Run help = run({"help"}, dir);
    CHECK(help.status == 0);
    CHECK(help.err.find("Subcommands:") != std::string::npos);
    CHECK(help.err.find("sweep") != std::string::npos);
    // every command with its options and their defaults
    CHECK(help.err.find("status") != std::string::npos);
    CHECK(help.err.find("--progress TEXT:{auto,always,never}=auto") != std::string::npos);
    CHECK(help.err.find("--transient FLOAT:POSITIVE=100") != std::string::npos);
    const Run bench_help = run({"bench", "--help"}, dir);
    CHECK(bench_help.status == 0);
    CHECK_FALSE(std::regex_search(bench_help.err, std::regex("[0-9]{20}")));
}

// ---- 12. what a new user trips on (issue "What a new user trips on") ----

TEST_CASE("fault 12: help COMMAND prints that command's help - an unknown one is named with the commands") {
    const fs::path dir = scratch("help_command");
    const Run sweep_help = run({"help", "sweep"}, dir);
    CAPTURE(sweep_help.err);
    CHECK(sweep_help.status == 0);
    CHECK(sweep_help.err.find("Run a sweep, or resume it when FILE.h5 exists\nUsage: ") == 0);
    CHECK(sweep_help.err.find("vibroshear sweep [OPTIONS] config") != std::string::npos);
    CHECK(sweep_help.err.find("--progress-interval FLOAT:POSITIVE=300") != std::string::npos);
    CHECK(sweep_help.err.find("--verbose") != std::string::npos);
    CHECK(sweep_help.err.find("--transient") == std::string::npos);  // bench's, not sweep's
    CHECK(sweep_help.err.find("Exit status: 0 every job finished; 1 bad input") != std::string::npos);
    const Run bench_help = run({"help", "bench"}, dir);
    CHECK(bench_help.status == 0);
    CHECK(bench_help.err.find("--transient FLOAT:POSITIVE=100") != std::string::npos);
    const Run unknown = run({"help", "swep"}, dir);
    CHECK(unknown.status == 1);
    CHECK(unknown.err == "vibroshear: help: unknown command \"swep\" (did you mean \"sweep\"?) (commands: sweep, merge, "
                         "rewindow, export, check, bench, status, help)\n");
    const Run far = run({"help", "frobnicate"}, dir);
    CHECK(far.status == 1);
    CHECK(far.err == "vibroshear: help: unknown command \"frobnicate\" (commands: sweep, merge, rewindow, export, check, "
                     "bench, status, help)\n");
    // the whole help as before, and the exit statuses in it
    const Run all = run({"help"}, dir);
    CHECK(all.status == 0);
    CHECK(all.err.find("--transient FLOAT:POSITIVE=100") != std::string::npos);
    const Run top = run({"--help"}, dir);
    CHECK(top.status == 0);
    CHECK(top.err.find("Exit status: 0 done; 1 bad input (config, command line, a file that does not exist, an output "
                       "path that is a directory, in a folder that does not exist or cannot be written): nothing was run "
                       "or written; 2 sweep, merge: some jobs failed; 3 sweep: interrupted") != std::string::npos);
}

TEST_CASE("fault 12: every command-line mistake has the program's prefix - mistyped options and commands get a did-you-mean") {
    const fs::path dir = scratch("did_you_mean");
    const fs::path config = write_config(dir, [](json&) {});
    const std::string c = config.string(), out = (dir / "s.h5").string();
    const std::vector<std::pair<std::vector<std::string>, std::string>> said = {
        {{"sweep", "nope.json", "--out", out},
         "vibroshear: sweep: config: nope.json does not exist\nvibroshear: run 'vibroshear help sweep' for its options\n"},
        {{"sweep", dir.string(), "--out", out},
         "vibroshear: sweep: config: " + dir.string() +
             " is a directory, not a file\nvibroshear: run 'vibroshear help sweep' for its options\n"},
        {{"sweep", c, "--out", out, "--thread", "2"},
         "vibroshear: sweep: unknown option --thread (did you mean --threads?)\nvibroshear: run 'vibroshear help sweep' "
         "for its options\n"},
        {{"sweep", c, "--out", out, "--progres=never"},
         "vibroshear: sweep: unknown option --progres (did you mean --progress?)\nvibroshear: run 'vibroshear help "
         "sweep' for its options\n"},
        {{"check", c, "--threds", "1", "--show-confi"},
         "vibroshear: check: unknown option --threds (did you mean --threads?)\nvibroshear: check: unknown option "
         "--show-confi (did you mean --show-config?)\nvibroshear: run 'vibroshear help check' for its options\n"},
        {{"check", "--bogus"},
         "vibroshear: check: unknown option --bogus (options: --help, -h, --threads, --ns-per-particle-step, "
         "--show-config)\nvibroshear: run 'vibroshear help check' for its options\n"},
        {{"sweep"}, "vibroshear: sweep: config is required\nvibroshear: run 'vibroshear help sweep' for its options\n"},
        {{"swep", c}, "vibroshear: unknown command \"swep\" (did you mean \"sweep\"?) (commands: sweep, merge, rewindow, "
                      "export, check, bench, status, help)\nvibroshear: run 'vibroshear help' for more information\n"},
        {{"--bogus"}, "vibroshear: unknown option --bogus (options: --help, -h, --version)\nvibroshear: run 'vibroshear "
                      "help' for the commands\n"},
    };
    for (const auto& [args, text] : said) {
        CAPTURE(args);
        const Run r = run(args, dir);
        CHECK(r.status == 1);
        CHECK(r.err == text);
    }
    CHECK_FALSE(fs::exists(dir / "s.h5"));
    CHECK_FALSE(fs::exists(journal_folder(dir / "s.h5")));
}

TEST_CASE("fault 12: each command says what it could not do - export's errors, an --out that cannot be written is exit 1") {
    const fs::path dir = scratch("own_errors");
    const fs::path config = write_config(dir, [](json&) {});
    const fs::path out = dir / "s.h5";
    REQUIRE(run({"sweep", config.string(), "--out", out.string(), "--progress", "never"}, dir).status == 0);
    // export into a folder that does not exist: bad input, nothing written, no resume advice
    const fs::path nowhere = dir / "no" / "p.csv";
    const Run missing = run({"export", out.string(), "--csv", nowhere.string()}, dir);
    CHECK(missing.status == 1);
    CHECK(missing.err == "vibroshear: export: --csv " + nowhere.string() + ": its folder " + (dir / "no").string() +
                             " does not exist (create it first)\n");
    const Run folder = run({"export", out.string(), "--csv", dir.string()}, dir);
    CHECK(folder.status == 1);
    CHECK(folder.err == "vibroshear: export: --csv " + dir.string() + " is a directory: give a file's name\n");
    // a write that fails (test hook: a full disk): exit 4, export's own words
    const fs::path csv = dir / "p.csv";
    const Run full = run({"export", out.string(), "--csv", csv.string()}, dir, "VIBROSHEAR_TEST_IO_FAULT=p.csv");
    CHECK(full.status == 4);
    CHECK(full.err == "vibroshear: export: cannot write the table: cannot write " + csv.string() +
                          ".tmp: No space left on device\nvibroshear: export: the results file is untouched: fix the "
                          "cause and run the same command again\n");
    CHECK_FALSE(fs::exists(csv));
    CHECK_FALSE(fs::exists(csv.string() + ".tmp"));
    const Run not_results = run({"export", config.string(), "--csv", csv.string()}, dir);
    CHECK(not_results.status == 1);
    CHECK(not_results.err.rfind("vibroshear: export: ", 0) == 0);
    for (const Run& r : {missing, folder, full, not_results}) CHECK(r.err.find("resume") == std::string::npos);
    // an --out whose folder cannot be written (procfs refuses every new file, even root's): exit 1, nothing run
    const Run proc = run({"sweep", config.string(), "--out", "/proc/x.h5"}, dir);
    CHECK(proc.status == 1);
    CHECK(proc.err.rfind("vibroshear: --out /proc/x.h5: cannot create files in its folder /proc: ", 0) == 0);
    CHECK(proc.err.find("resume") == std::string::npos);
    CHECK(proc.err.find("jobs") == std::string::npos);  // refused before the first line: nothing ran
    const Run proc_csv = run({"export", out.string(), "--csv", "/proc/p.csv"}, dir);
    CHECK(proc_csv.status == 1);
    CHECK(proc_csv.err.rfind("vibroshear: export: --csv /proc/p.csv: cannot create files in its folder /proc: ", 0) == 0);
}

TEST_CASE("fault 12: a grid value given twice is named in a warning by check and sweep - the sweep still runs") {
    const fs::path dir = scratch("duplicate_values");
    const fs::path config = write_config(dir, [](json& j) {
        j["grid"]["frequency"] = {0.5, 0.5};
        j["grid"]["pressure"] = {1, 4, 1, 1};
    });
    const std::string warnings = "vibroshear: warning: grid.pressure: 1 is given 3 times; its jobs run once\n"
                                 "vibroshear: warning: grid.frequency: 0.5 is given 2 times; its jobs run once\n";
    const Run check = run({"check", config.string()}, dir);
    CAPTURE(check.err);
    CHECK(check.status == 0);
    CHECK(check.err.rfind(warnings, 0) == 0);
    CHECK(check.err.find("valid, 6 jobs") != std::string::npos);
    const Run sweep = run({"sweep", config.string(), "--out", (dir / "s.h5").string(), "--progress", "never"}, dir);
    CAPTURE(sweep.err);
    CHECK(sweep.status == 0);
    CHECK(sweep.err.rfind(warnings, 0) == 0);
    CHECK(sweep.err.find("vibroshear: 6 of 6 jobs finished") != std::string::npos);
    // tiny.json itself: no such warning
    const Run plain = run({"check", write_config(dir, [](json&) {}, "plain.json").string()}, dir);
    CHECK(plain.err.find("is given") == std::string::npos);
}

TEST_CASE("fault 12: check --show-config prints the resolved config, every default filled in") {
    const fs::path dir = scratch("show_config");
    const fs::path config = write_config(dir, [](json&) {});
    const Run r = run({"check", config.string(), "--show-config"}, dir);
    CAPTURE(r.err);
    REQUIRE(r.status == 0);
    const std::string header = "resolved config (every default filled in: what the sweep runs):\n";
    const std::size_t at = r.err.find(header);
    REQUIRE(at != std::string::npos);
    const json shown = json::parse(r.err.substr(at + header.size()));
    CHECK(shown == load_config(config).resolved);
    CHECK(shown["scene"].contains("restitution"));  // a default tiny.json does not give
    CHECK(shown["scene"]["particles"] == 150);
    CHECK(r.err.find("\n  \"scene\": {\n") != std::string::npos);  // pretty-printed
    CHECK(run({"check", config.string()}, dir).err.find("resolved config") == std::string::npos);
}

TEST_CASE("fault 12: merge's I/O error says what merge could not do - the same merge then finishes it") {
    const fs::path dir = scratch("merge_io");
    const fs::path config = write_config(dir, [](json&) {});
    for (const char* shard : {"1/2", "2/2"}) {
        const std::string name = std::string("s") + shard[0] + ".h5";
        REQUIRE(run({"sweep", config.string(), "--out", (dir / name).string(), "--shard", shard, "--progress", "never"}, dir)
                    .status == 0);
    }
    const fs::path out = dir / "m.h5";
    const std::vector<std::string> merge = {"merge", out.string(), (dir / "s1.h5").string(), (dir / "s2.h5").string()};
    const Run full = run(merge, dir, "VIBROSHEAR_TEST_IO_FAULT=m.h5.tmp");
    CHECK(full.status == 4);
    CHECK(full.err == "vibroshear: merge: I/O error: cannot write " + out.string() +
                          ".tmp: No space left on device\nvibroshear: merge: " + out.string() +
                          " is not complete; the shards are untouched: fix the cause and run the same command again\n");
    const Run again = run(merge, dir);
    CAPTURE(again.err);
    CHECK(again.status == 0);
    CHECK(again.err.find("vibroshear merge: 6 of 6 jobs finished") != std::string::npos);
}
