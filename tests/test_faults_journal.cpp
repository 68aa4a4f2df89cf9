// Faults a new user meets (docs/reliability.md) in what a sweep keeps on disk, each
// reproduced: job records altered, truncated or of another job; checkpoints of another
// job or another N; a full disk or a folder that cannot be written under the journal or
// the results file. Each sweep resumes to the results of one never disturbed.
#include <doctest/doctest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <hdf5.h>

#include "sweep/config/config.hpp"
#include "sweep/plan/grid.hpp"
#include "sweep/io/h5.hpp"
#include "sweep/io/job_record.hpp"
#include "sweep/run/job_runner.hpp"
#include "sweep/run/journal.hpp"

#include "cli_helpers.hpp"
#include "fault_helpers.hpp"

namespace fs = std::filesystem;
using namespace vibroshear;
using nlohmann::json;
using namespace vibroshear::testing;
using namespace vibroshear::testing::fault_tests;

namespace {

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
        // Test hook (sweep/io/io_error.hpp): writes whose path contains `where` fail with ENOSPC.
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
