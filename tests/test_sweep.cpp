// End to end: a tiny sweep through the real executable; thread-count independence;
// kill -9 at random moments and resume; a changed config refused; a failing job
// recorded while the others carry on; checkpoint and restore bit for bit.
#include <doctest/doctest.h>

#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <functional>
#include <map>
#include <numbers>
#include <random>
#include <regex>
#include <sstream>
#include <thread>

#include "sweep/run/bench.hpp"
#include "sweep/config/config.hpp"
#include "sweep/plan/grid.hpp"
#include "sweep/io/h5.hpp"
#include "sweep/run/job_runner.hpp"
#include "sweep/run/journal.hpp"

#include "cli_helpers.hpp"
#include "sweep/run/progress.hpp"
#include "sweep/run/snapshot.hpp"

namespace fs = std::filesystem;
using namespace vibroshear;

using namespace vibroshear::testing;

namespace {

fs::path scratch(const std::string& name) { return scratch_folder(name); }

// Two outcomes of one job the same, bit for bit: how it ended, its window, every series.
void check_same_outcome(const JobOutcome& a, const JobOutcome& b) {
    CHECK(a.steps == b.steps);
    CHECK(a.failed == b.failed);
    CHECK(a.max_overlap == b.max_overlap);
    CHECK(a.window == b.window);
    CHECK(a.production_stop == b.production_stop);
    CHECK(a.series.t == b.series.t);
    CHECK(a.series.H == b.series.H);
    CHECK(a.series.mu == b.series.mu);
    CHECK(a.series.Fz_top == b.series.Fz_top);
    CHECK(a.series.Fz_bottom == b.series.Fz_bottom);
    CHECK(a.series.power == b.series.power);
    CHECK(a.series.max_overlap == b.series.max_overlap);
}

// The newest write time of the files in the given folders of a journal (or the epoch): a
// kill waits until a run has written one more, so that it lands inside the sweep however
// slow or fast the machine is.
fs::file_time_type newest_write(const fs::path& journal, std::initializer_list<const char*> folders) {
    auto t = fs::file_time_type::min();
    std::error_code ec;
    for (const char* sub : folders)
        for (const auto& e : fs::directory_iterator(journal / sub, ec)) {
            const auto when = fs::last_write_time(e.path(), ec);  // a temporary may vanish meanwhile
            if (!ec) t = std::max(t, when);
        }
    return t;
}

// Runs `vibroshear sweep config --out out` `attempts` times, each killed with SIGKILL a
// random 0 .. max_ms ms after it has written one more file into the journal's `folders`;
// how many of the kills landed (a run that ended first is not counted).
int kill_at_random(const fs::path& config, const fs::path& out, const fs::path& dir,
                   std::initializer_list<const char*> folders, int attempts, int max_ms) {
    const fs::path journal = fs::path(out.string() + ".journal");
    std::mt19937 rng(std::random_device{}());
    std::uniform_int_distribution<int> delay_ms(0, max_ms);
    int kills = 0;
    for (int attempt = 0; attempt < attempts; ++attempt) {
        const auto before = newest_write(journal, folders);
        const pid_t pid = spawn({"sweep", config.string(), "--out", out.string()}, dir / "killed.txt");
        for (int waited = 0; waited < 60000 && newest_write(journal, folders) <= before; waited += 5)
            std::this_thread::sleep_for(std::chrono::milliseconds(5));
        const int ms = delay_ms(rng);
        std::this_thread::sleep_for(std::chrono::milliseconds(ms));
        if (::kill(pid, SIGKILL) == 0 && wait_for(pid) == -SIGKILL) {
            ++kills;
            MESSAGE("killed " << ms << " ms after a new file in the journal");
        } else {
            wait_for(pid);
        }
    }
    return kills;
}

}  // namespace

TEST_CASE("a tiny sweep runs end to end - its file passes the schema - export writes the table") {
    const fs::path dir = scratch("end_to_end");
    const fs::path out = dir / "tiny.h5";
    const Run r = run({"sweep", (source_dir / "configs" / "tiny.json").string(), "--out", out.string()}, dir);
    CAPTURE(r.err);
    REQUIRE(r.status == 0);
    CHECK(r.err.find("6 of 6 jobs finished") != std::string::npos);
    const int rc = std::system(("/usr/bin/python3 " + (source_dir / "tools" / "validate_results.py").string() + " " +
                                out.string() + " > " + (dir / "validate.txt").string() + " 2>&1")
                                   .c_str());
    CAPTURE(slurp(dir / "validate.txt"));
    CHECK(rc == 0);
    const Run e = run({"export", out.string(), "--csv", (dir / "table.csv").string()}, dir);
    REQUIRE(e.status == 0);
    std::istringstream csv(slurp(dir / "table.csv"));
    std::string header, line;
    std::getline(csv, header);
    CHECK(header.rfind("p,f,A,u,Gamma,mu,mu_err,mu0,phase", 0) == 0);
    int rows = 0;
    while (std::getline(csv, line)) ++rows;
    CHECK(rows == 6);
    // --csv - writes the same table to standard output, and no file named "-"
    const Run piped = run({"export", out.string(), "--csv", "-"}, dir);
    REQUIRE(piped.status == 0);
    CHECK(piped.err == slurp(dir / "table.csv"));
    CHECK_FALSE(fs::exists(fs::current_path() / "-"));  // where a file named "-" would land
    // Every figure, drawn from this sweep's file by the one figure command.
    const fs::path figures = dir / "figures";
    const int plotted = std::system(("/usr/bin/python3 " + (source_dir / "tools" / "plot_results.py").string() + " " +
                                     out.string() + " --out " + figures.string() + " > " +
                                     (dir / "plot.txt").string() + " 2>&1")
                                        .c_str());
    CAPTURE(slurp(dir / "plot.txt"));
    CHECK(plotted == 0);
    for (const char* png : {"mu_vs_u.png", "mu_ratio_vs_gamma.png", "sigmaH_vs_gamma.png", "phase_diagram.png",
                            "H_histograms.png"}) {
        CAPTURE(png);
        CHECK(fs::exists(figures / png));
        if (fs::exists(figures / png)) CHECK(fs::file_size(figures / png) > 10000);
    }
    CHECK(r.err.find("measured phase agrees with eqs. 2-3 for") != std::string::npos);
    // Running the same command again on the finished file changes nothing.
    const auto before = contents(out);
    const Run again = run({"sweep", (source_dir / "configs" / "tiny.json").string(), "--out", out.string()}, dir);
    CHECK(again.status == 0);
    CHECK(again.err.find("6 from an earlier run") != std::string::npos);
    check_same(before, contents(out));
}

TEST_CASE("snapshots asked for are written as extended XYZ and render like Fig. 1") {
    const fs::path dir = scratch("snapshots");
    const fs::path config = write_config(dir, [](nlohmann::json& j) {
        j["output"]["snapshots"] = {0.0, 2.0};
        j["grid"]["pressure"] = {1};
        j["grid"]["amplitude"] = {1};
    });
    const fs::path out = dir / "s.h5";
    REQUIRE(run({"sweep", config.string(), "--out", out.string()}, dir).status == 0);
    // One trajectory per job, named by its point, with a frame per time.
    std::vector<std::string> snaps;
    for (const auto& e : fs::directory_iterator(snapshot_folder(out))) snaps.push_back(e.path().filename().string());
    std::sort(snaps.begin(), snaps.end());
    CHECK(snaps == std::vector<std::string>{"p1_f0.5_A1_r0.xyz", "p1_f0_A0_r0.xyz"});
    REQUIRE(!snaps.empty());
    std::ifstream in(snapshot_folder(out) / snaps.front());
    std::string count, header, line;
    std::getline(in, count);
    std::getline(in, header);
    CHECK(std::stoi(count) == 150 + 2 * 36);
    CHECK(header.find("Properties=species:S:1:pos:R:3:radius:R:1:velo:R:3") != std::string::npos);
    CHECK(header.find(" Origin=\"0 0 ") != std::string::npos);
    CHECK(header.find(" Time=0 ") != std::string::npos);
    CHECK(header.find("species_roles=\"Si grain, B vibrating plane (bottom), Ti shearing plane (top)\"") !=
          std::string::npos);
    int frames = 1;
    while (std::getline(in, line))
        if (line == count) ++frames;
    CHECK(frames == 2);
    // A time past the window is refused by check (and by sweep), naming the key and value.
    const fs::path late = write_config(dir, [](nlohmann::json& j) { j["output"]["snapshots"] = {1.0, 4.5}; }, "late.json");
    const Run refused = run({"check", late.string()}, dir);
    CAPTURE(refused.err);
    CHECK(refused.status == 1);
    CHECK(refused.err.find("output.snapshots[1]: 4.5 d/V is past the production window of p=1 f=0 A=0 (3.98") !=
          std::string::npos);
    CHECK(run({"sweep", late.string(), "--out", (dir / "late.h5").string()}, dir).status == 1);
    CHECK_FALSE(fs::exists(dir / "late.h5.journal"));
    const int rc = std::system(("/usr/bin/python3 " + (source_dir / "tools" / "render_snapshot.py").string() + " " +
                                (snapshot_folder(out) / snaps.front()).string() + " --out " + (dir / "snap.png").string() + " > " +
                                (dir / "render.txt").string() + " 2>&1")
                                   .c_str());
    CAPTURE(slurp(dir / "render.txt"));
    CHECK(rc == 0);
    CHECK(fs::exists(dir / "snap.png"));
}

TEST_CASE("1 thread and 2 threads give identical files (apart from timings)") {
    const fs::path dir = scratch("threads");
    const fs::path config = write_config(dir, [](nlohmann::json& j) { j["run"]["replicas"] = 2; });
    const Run one = run({"sweep", config.string(), "--out", (dir / "one.h5").string(), "--threads", "1"}, dir);
    const Run two = run({"sweep", config.string(), "--out", (dir / "two.h5").string(), "--threads", "2"}, dir);
    REQUIRE(one.status == 0);
    REQUIRE(two.status == 0);
    check_same(contents(dir / "one.h5"), contents(dir / "two.h5"));
}

TEST_CASE("adaptive: rounds of replicas and refined frequencies, the same file on 1 and 2 threads") {
    const fs::path dir = scratch("adaptive_threads");
    const fs::path config = write_config(dir, [](nlohmann::json& j) { make_adaptive(j); });
    const Run one = run({"sweep", config.string(), "--out", (dir / "one.h5").string(), "--threads", "1"}, dir);
    const Run two = run({"sweep", config.string(), "--out", (dir / "two.h5").string(), "--threads", "2"}, dir);
    CAPTURE(two.err);
    REQUIRE(one.status == 0);
    REQUIRE(two.status == 0);
    CHECK(two.err.find("adaptive rounds") != std::string::npos);
    const auto a = contents(dir / "one.h5");
    check_same(a, contents(dir / "two.h5"));
    // The file has the adaptive columns and the boundaries; more jobs than the first round's 6.
    CHECK(a.count("/points/decided") == 1);
    CHECK(a.count("/points/refined") == 1);
    CHECK(a.count("/jobs/overlap_exceeded") == 1);
    CHECK(a.at("/boundaries/boundary") == "weakening;superlubric;");
    const h5::File f = h5::File::open_read(dir / "one.h5");
    CHECK(f.open_group("jobs").open_dataset("id").read<std::uint64_t>().size() > 6);
    // Done: the same command runs nothing more.
    const Run again = run({"sweep", config.string(), "--out", (dir / "one.h5").string(), "--threads", "2"}, dir);
    CHECK(again.status == 0);
    CHECK(again.err.find("time:") == std::string::npos);
    check_same(a, contents(dir / "one.h5"));
    // export --boundaries: one row per (p, A) and boundary.
    const Run exported = run({"export", (dir / "one.h5").string(), "--csv", (dir / "b.csv").string(), "--boundaries"}, dir);
    REQUIRE(exported.status == 0);
    CHECK(slurp(dir / "b.csv").rfind("p,A,boundary,u_low,u_high,status,", 0) == 0);
}

TEST_CASE("adaptive: a sweep killed with SIGKILL between and inside rounds resumes to the uninterrupted file") {
    const fs::path dir = scratch("adaptive_kill");
    const fs::path config = write_config(dir, [](nlohmann::json& j) {
        make_adaptive(j);
        j["run"]["production"] = 30;
        j["run"]["checkpoint_interval"] = 0.7;
    });
    const Run reference = run({"sweep", config.string(), "--out", (dir / "reference.h5").string()}, dir);
    REQUIRE(reference.status == 0);
    const fs::path out = dir / "killed.h5";
    // Each kill lands inside a job or between rounds (after a new checkpoint or record).
    const int kills = kill_at_random(config, out, dir, {"checkpoints", "jobs"}, 4, 300);
    CHECK(kills >= 1);
    const Run resumed = run({"sweep", config.string(), "--out", out.string()}, dir);
    CAPTURE(resumed.err);
    REQUIRE(resumed.status == 0);
    check_same(contents(dir / "reference.h5"), contents(out));
}

TEST_CASE("a sweep says where its time went: the shares of the engine, checkpoints, the jobs' rest and outside sum to 100 %") {
    const fs::path dir = scratch("timing");
    const fs::path config = write_config(dir, [](nlohmann::json& j) { j["run"]["checkpoint_interval"] = 1.0; });
    const Run r = run({"sweep", config.string(), "--out", (dir / "out.h5").string(), "--threads", "2", "--verbose"}, dir);
    REQUIRE(r.status == 0);
    const std::regex line(R"(time: ([0-9.e+-]+) s x 2 threads = ([0-9.e+-]+) thread-s: engine ([0-9.]+) %, checkpoints )"
                          R"(([0-9.]+) %, the jobs' setup and samples ([0-9.-]+) %, outside the jobs \(.*\) ([0-9.-]+) %; )"
                          R"(the writer thread's CPU \(.*\) ([0-9.]+) %)");
    std::smatch m;
    REQUIRE_MESSAGE(std::regex_search(r.err, m, line), r.err);
    const auto num = [&](int k) { return std::stod(m[k].str()); };
    CHECK(num(2) == doctest::Approx(2 * num(1)).epsilon(1e-3));
    CHECK(num(3) > 0.0);  // the engine ran
    CHECK(num(4) > 0.0);  // a checkpoint every d/V: some were written
    CHECK(num(5) >= 0.0);
    CHECK(num(6) >= 0.0);
    CHECK(num(3) + num(4) + num(5) + num(6) == doctest::Approx(100.0).epsilon(1e-3));
    CHECK(num(7) > 0.0);  // the writer wrote records and the results file
    // Resumed with nothing left to run: no time line (nothing was timed).
    const Run again = run({"sweep", config.string(), "--out", (dir / "out.h5").string(), "--threads", "2", "--verbose"}, dir);
    REQUIRE(again.status == 0);
    CHECK(again.err.find("time:") == std::string::npos);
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

TEST_CASE("a job's results do not depend on run.checkpoint_interval, resumed or not") {
    // The same jobs (same identity and seed: checkpoint_interval stays in the identity,
    // so two sweeps differing in it differ in their seeds) run with a checkpoint every
    // 1 d/V and every 0.3 d/V, and resumed from the 0.3 d/V checkpoints: one outcome.
    const SweepConfig config = load_config(source_dir / "configs" / "tiny.json");
    REQUIRE(config.run.checkpoint_interval == 1.0);
    const auto jobs = expand_grid(config);
    const fs::path file = scratch("checkpoint_interval") / "checkpoint.bin";
    for (const std::size_t index : {std::size_t{0}, jobs.size() - 1}) {
        CAPTURE(index);
        const JobSpec& every_1 = jobs[index];
        JobSpec every_03 = every_1;
        every_03.run.checkpoint_interval = 0.3;
        const auto a = run_job(every_1, std::nullopt, {});
        std::vector<JobCheckpoint> checkpoints;
        JobHooks hooks;
        hooks.checkpoint = [&](const JobCheckpoint& c) { checkpoints.push_back(c); };
        const auto b = run_job(every_03, std::nullopt, hooks);
        REQUIRE(a);
        REQUIRE(b);
        check_same_outcome(*a, *b);
        REQUIRE(checkpoints.size() >= 15);
        for (const std::size_t k : {std::size_t{1}, checkpoints.size() / 2, checkpoints.size() - 2}) {
            CAPTURE(k);
            write_checkpoint(file, checkpoints[k]);
            const auto resumed = run_job(every_03, read_checkpoint(file), {});
            REQUIRE(resumed);
            check_same_outcome(*a, *resumed);
        }
    }
}

TEST_CASE("a Hertz job with size dispersity resumed from its checkpoint files is the job run straight through") {
    SweepConfig config = load_config(source_dir / "configs" / "tiny.json");
    config.scene.contact_law = ContactLaw::hertz;
    config.scene.dispersity = 0.4;
    const JobSpec job = expand_grid(config).back();
    std::vector<JobCheckpoint> checkpoints;
    JobHooks hooks;
    hooks.energy = true;
    hooks.checkpoint = [&](const JobCheckpoint& c) { checkpoints.push_back(c); };
    const auto straight = run_job(job, std::nullopt, hooks);
    REQUIRE(straight);
    CHECK(!straight->failed);
    CHECK(std::abs(straight->energy.balance_error()) < 0.01);
    REQUIRE(checkpoints.size() >= 3);
    CHECK(checkpoints[0].state.diameter.size() == static_cast<std::size_t>(config.scene.particles));
    const fs::path file = scratch("hertz_dispersed") / "checkpoint.bin";
    hooks.checkpoint = nullptr;
    for (const std::size_t k : {std::size_t{0}, checkpoints.size() - 1}) {
        CAPTURE(k);
        write_checkpoint(file, checkpoints[k]);
        CHECK(read_checkpoint(file)->state.diameter == checkpoints[k].state.diameter);
        const auto resumed = run_job(job, read_checkpoint(file), hooks);
        REQUIRE(resumed);
        check_same_outcome(*straight, *resumed);
        CHECK(resumed->energy.dissipated == straight->energy.dissipated);
    }
}

TEST_CASE("a checkpoint of format 04 (before the diameters) still resumes a job without dispersity") {
    const SweepConfig config = load_config(source_dir / "configs" / "tiny.json");
    const JobSpec job = expand_grid(config).back();
    std::vector<JobCheckpoint> checkpoints;
    JobHooks hooks;
    hooks.checkpoint = [&](const JobCheckpoint& c) { checkpoints.push_back(c); };
    const auto straight = run_job(job, std::nullopt, hooks);
    REQUIRE(straight);
    REQUIRE(checkpoints.size() >= 2);
    const fs::path file = scratch("checkpoint_04") / "checkpoint.bin";
    write_checkpoint(file, checkpoints[checkpoints.size() / 2]);
    // As format 04 wrote it: its magic, no diameter array (an empty one is its length,
    // 8 bytes of zero, before the trailing checksum), and the checksum of those bytes.
    std::string bytes;
    {
        std::ifstream in(file, std::ios::binary);
        bytes.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
    }
    REQUIRE(bytes.size() > 24);
    REQUIRE(bytes.compare(0, 8, "VSCKPT05") == 0);
    REQUIRE(bytes.compare(bytes.size() - 16, 8, std::string(8, '\0')) == 0);
    bytes[7] = '4';
    bytes.erase(bytes.size() - 16);
    std::uint64_t h = 0xcbf29ce484222325ULL;
    for (const char c : bytes) {
        h ^= static_cast<unsigned char>(c);
        h *= 0x100000001b3ULL;
    }
    bytes.append(reinterpret_cast<const char*>(&h), sizeof h);
    {
        std::ofstream out(file, std::ios::binary | std::ios::trunc);
        out << bytes;
    }
    const auto old = read_checkpoint(file);
    REQUIRE(old);
    CHECK(old->state.diameter.empty());
    const auto resumed = run_job(job, old, {});
    REQUIRE(resumed);
    check_same_outcome(*straight, *resumed);
}

TEST_CASE("output.energy: each job's balance closes to 1 %, the rest of the file is bit for bit the one without it") {
    const fs::path dir = scratch("energy");
    const fs::path with = write_config(dir, [](nlohmann::json& j) { j["output"]["energy"] = true; });
    const Run on = run({"sweep", with.string(), "--out", (dir / "on.h5").string()}, dir);
    CAPTURE(on.err);
    REQUIRE(on.status == 0);
    const Run off = run({"sweep", (source_dir / "configs" / "tiny.json").string(), "--out", (dir / "off.h5").string()}, dir);
    REQUIRE(off.status == 0);
    const int rc = std::system(("/usr/bin/python3 " + (source_dir / "tools" / "validate_results.py").string() + " " +
                                (dir / "on.h5").string() + " > " + (dir / "validate.txt").string() + " 2>&1")
                                   .c_str());
    CAPTURE(slurp(dir / "validate.txt"));
    CHECK(rc == 0);
    auto a = contents(dir / "on.h5");
    const auto b = contents(dir / "off.h5");
    {
        const h5::File f = h5::File::open_read(dir / "on.h5");
        const h5::Group g = f.open_group("jobs");
        const auto error = g.open_dataset("energy_balance_error").read<double>();
        const auto in = g.open_dataset("energy_in").read<double>();
        const auto dissipated = g.open_dataset("energy_dissipated").read<double>();
        REQUIRE(error.size() == 6);
        for (std::size_t i = 0; i < error.size(); ++i) {
            CAPTURE(i);
            CAPTURE(error[i]);
            CHECK(std::abs(error[i]) < 0.01);
            CHECK(in[i] > 0.0);
            CHECK(dissipated[i] > 0.0);
        }
        const auto names = h5::File::open_read(dir / "off.h5").open_group("jobs").members();
        CHECK(std::find(names.begin(), names.end(), "energy_in") == names.end());  // nothing written unless asked
    }
    for (auto it = a.begin(); it != a.end();)
        it = it->first.starts_with("/jobs/energy_") && it->first != "/jobs/energy_penalty" ? a.erase(it) : std::next(it);
    check_same(a, b);
}

TEST_CASE("the energy account of a job resumed from a checkpoint is that of the job run straight through") {
    const SweepConfig config = load_config(source_dir / "configs" / "tiny.json");
    const JobSpec job = expand_grid(config).back();
    JobHooks hooks;
    hooks.energy = true;
    std::vector<JobCheckpoint> checkpoints;
    hooks.checkpoint = [&](const JobCheckpoint& c) { checkpoints.push_back(c); };
    const auto straight = run_job(job, std::nullopt, hooks);
    REQUIRE(straight);
    REQUIRE(straight->energy.on);
    CHECK(std::abs(straight->energy.balance_error()) < 0.01);
    const auto plain = run_job(job, std::nullopt, {});
    REQUIRE(plain);
    CHECK(!plain->energy.on);
    CHECK(plain->series.mu == straight->series.mu);
    const fs::path file = scratch("energy_resume") / "checkpoint.bin";
    hooks.checkpoint = nullptr;
    for (const std::size_t k : {std::size_t{0}, checkpoints.size() - 1}) {  // in the transient, in the window
        CAPTURE(k);
        write_checkpoint(file, checkpoints[k]);
        const auto resumed = run_job(job, read_checkpoint(file), hooks);
        REQUIRE(resumed);
        CHECK(resumed->energy.on);
        CHECK(resumed->energy.dissipated == straight->energy.dissipated);
        CHECK(resumed->energy.work_bottom == straight->energy.work_bottom);
        CHECK(resumed->energy.work_shear == straight->energy.work_shear);
        CHECK(resumed->energy.kinetic_change == straight->energy.kinetic_change);
        CHECK(resumed->energy.elastic_change == straight->energy.elastic_change);
    }
}

TEST_CASE("replicas: independent runs of each state point, combined in /points - replica 0 is the lone run") {
    const fs::path dir = scratch("replicas");
    const fs::path one = write_config(dir, [](nlohmann::json& j) { j["grid"]["amplitude"] = {1}; });
    const fs::path cfg_one = dir / "one.json";
    fs::rename(one, cfg_one);
    const fs::path three = write_config(dir, [](nlohmann::json& j) {
        j["grid"]["amplitude"] = {1};
        j["run"]["replicas"] = 3;
    });
    const Run a = run({"sweep", cfg_one.string(), "--out", (dir / "one.h5").string()}, dir);
    const Run b = run({"sweep", three.string(), "--out", (dir / "three.h5").string()}, dir);
    CAPTURE(b.err);
    REQUIRE(a.status == 0);
    REQUIRE(b.status == 0);
    CHECK(b.err.find("12 of 12 jobs finished") != std::string::npos);  // 2 p x (1 + 1) points x 3

    const h5::File f1 = h5::File::open_read(dir / "one.h5");
    const h5::File f3 = h5::File::open_read(dir / "three.h5");
    const h5::Group j1 = f1.open_group("jobs"), j3 = f3.open_group("jobs"), pts = f3.open_group("points");
    const auto ids1 = j1.open_dataset("id").read<std::uint64_t>();
    const auto ids3 = j3.open_dataset("id").read<std::uint64_t>();
    const auto replica = j3.open_dataset("replica").read<std::int64_t>();
    const auto point = j3.open_dataset("point").read<std::int64_t>();
    const auto seeds = j3.open_dataset("seed").read<std::uint64_t>();
    const auto mu1 = j1.open_dataset("mu").read<double>();
    const auto mu3 = j3.open_dataset("mu").read<double>();
    REQUIRE(ids3.size() == 12);
    REQUIRE(ids1.size() == 4);
    for (std::size_t i = 0; i < 12; ++i) {
        CAPTURE(i);
        CHECK(replica[i] == static_cast<std::int64_t>(i % 3));
        CHECK(point[i] == static_cast<std::int64_t>(i / 3));
        // replica 0 is the job of the sweep without replicas, bit for bit
        if (i % 3 == 0) {
            CHECK(ids3[i] == ids1[i / 3]);
            CHECK(std::memcmp(&mu3[i], &mu1[i / 3], sizeof(double)) == 0);
        } else {
            CHECK(ids3[i] != ids3[i - 1]);
            CHECK(seeds[i] != seeds[i - 1]);
            CHECK(mu3[i] != mu3[i - 1]);  // another placement, another run
        }
    }
    // /points: the mean of its replicas, their spread, an error at least the spread's
    const auto mu = pts.open_dataset("mu").read<double>();
    const auto err = pts.open_dataset("mu_err").read<double>();
    const auto spread = pts.open_dataset("mu_spread").read<double>();
    const auto n = pts.open_dataset("n_replicas").read<std::int64_t>();
    REQUIRE(mu.size() == 4);
    for (std::size_t k = 0; k < 4; ++k) {
        CAPTURE(k);
        const double m = (mu3[3 * k] + mu3[3 * k + 1] + mu3[3 * k + 2]) / 3;
        double ss = 0;
        for (int r = 0; r < 3; ++r) ss += (mu3[3 * k + r] - m) * (mu3[3 * k + r] - m);
        CHECK(mu[k] == doctest::Approx(m).epsilon(1e-14));
        CHECK(spread[k] == doctest::Approx(std::sqrt(ss / 2)).epsilon(1e-12));
        CHECK(err[k] >= spread[k] / std::sqrt(3.0) * (1 - 1e-12));
        CHECK(n[k] == 3);
    }
    // the points table exports one row per point
    const Run e = run({"export", (dir / "three.h5").string(), "--csv", (dir / "points.csv").string(), "--points"}, dir);
    REQUIRE(e.status == 0);
    std::istringstream csv(slurp(dir / "points.csv"));
    std::string line;
    int rows = -1;
    while (std::getline(csv, line)) ++rows;
    CHECK(rows == 4);

    // Raising run.replicas on a finished sweep reuses its runs and adds the others: the
    // file is then that of the sweep run with 3 replicas from the start; lowering it
    // again gives back the first file.
    const auto first = contents(dir / "one.h5");
    fs::copy_file(dir / "one.h5", dir / "grown.h5");
    fs::copy(dir / "one.h5.journal", dir / "grown.h5.journal", fs::copy_options::recursive);
    const Run grown = run({"sweep", three.string(), "--out", (dir / "grown.h5").string()}, dir);
    CAPTURE(grown.err);
    REQUIRE(grown.status == 0);
    CHECK(grown.err.find("config changes that keep every finished job (run.reference_replicas: 1 -> 3; run.replicas: 1 -> 3): 4 finished jobs reused, 8 jobs to run") != std::string::npos);
    check_same(contents(dir / "three.h5"), contents(dir / "grown.h5"));
    const Run shrunk = run({"sweep", cfg_one.string(), "--out", (dir / "grown.h5").string()}, dir);
    CAPTURE(shrunk.err);
    REQUIRE(shrunk.status == 0);
    CHECK(shrunk.err.find("config changes that keep every finished job (run.reference_replicas: 3 -> 1; run.replicas: 3 -> 1): 4 finished jobs reused, 0 jobs to run") != std::string::npos);
    check_same(first, contents(dir / "grown.h5"));
}

TEST_CASE("setting axes: each combination its own points and reference, a leading dimension of the phase diagram") {
    const fs::path dir = scratch("settings");
    const fs::path config = write_config(dir, [](nlohmann::json& j) {
        j["scene"]["dt_fraction"] = {0.02, 0.03};
        j["grid"]["amplitude"] = {1};
    });
    const Run r = run({"sweep", config.string(), "--out", (dir / "s.h5").string()}, dir);
    CAPTURE(r.err);
    REQUIRE(r.status == 0);
    const h5::File f = h5::File::open_read(dir / "s.h5");
    const h5::Group pts = f.open_group("points"), g = f.open_group("phase_diagram");
    const auto dtf = pts.open_dataset("dt_fraction").read<double>();
    const auto mu = pts.open_dataset("mu").read<double>();
    const auto mu0 = pts.open_dataset("mu0").read<double>();
    REQUIRE(dtf.size() == 8);  // 2 settings x 2 pressures x (reference + 1)
    CHECK(dtf == std::vector<double>{0.02, 0.02, 0.02, 0.02, 0.03, 0.03, 0.03, 0.03});
    // each vibrated point's mu0 is the reference of its own settings and pressure
    CHECK(mu0[1] == mu[0]);
    CHECK(mu0[3] == mu[2]);
    CHECK(mu0[5] == mu[4]);
    CHECK(mu0[7] == mu[6]);
    CHECK(mu[0] != mu[4]);  // another time step, another run
    CHECK(g.open_dataset("dt_fraction").read<double>() == std::vector<double>{0.02, 0.03});
    CHECK(g.open_dataset("mu").dims() == std::vector<hsize_t>{2, 2, 1, 1});
    CHECK(g.open_dataset("mu0").dims() == std::vector<hsize_t>{2, 2});
    const auto grid_mu = g.open_dataset("mu").read<double>();
    CHECK(grid_mu[0] == mu[1]);  // dt 0.02, p = 1
    CHECK(grid_mu[3] == mu[7]);  // dt 0.03, p = 4
    CHECK(g.open_dataset("mu").is_attached(g.open_dataset("dt_fraction"), 0));
    CHECK(g.open_dataset("mu").is_attached(g.open_dataset("A"), 3));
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

TEST_CASE("status: from another shell while a sweep runs, after a kill, and once it is done") {
    const fs::path dir = scratch("status");
    const fs::path out = dir / "s.h5";
    const fs::path config = write_config(dir, [](nlohmann::json& j) {
        j["run"]["production"] = 40;
        j["run"]["checkpoint_interval"] = 0.5;
    });
    // No journal yet: a clear error.
    const Run none = run({"status", out.string()}, dir);
    CHECK(none.status == 1);
    CHECK(none.err.find("no journal") != std::string::npos);

    const pid_t sweep = spawn({"sweep", config.string(), "--out", out.string(), "--threads", "1"}, dir / "sweep.txt");
    // Poll until the running job has a checkpoint.
    Run seen;
    const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(120);
    while (std::chrono::steady_clock::now() < until) {
        seen = run({"status", out.string()}, dir);
        if (seen.err.find("1 running") != std::string::npos && seen.err.find("checkpoint at") != std::string::npos) break;
        std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    CAPTURE(seen.err);
    CHECK(seen.status == 0);
    CHECK(seen.err.find("s.h5: 6 jobs: ") != std::string::npos);
    CHECK(seen.err.find("1 running") != std::string::npos);
    CHECK(seen.err.find("a sweep is running on it (pid " + std::to_string(sweep)) != std::string::npos);
    CHECK(seen.err.find("  running     p=") != std::string::npos);
    ::kill(sweep, SIGKILL);
    wait_for(sweep);

    // Killed: the started job is interrupted, with its checkpoint; the journal path works too.
    const Run killed = run({"status", journal_folder(out).string()}, dir);
    CAPTURE(killed.err);
    CHECK(killed.err.find("0 running, 1 interrupted") != std::string::npos);
    CHECK(killed.err.find("no sweep is running on it: the same sweep command resumes it") != std::string::npos);
    CHECK(killed.err.find("  interrupted p=") != std::string::npos);

    REQUIRE(run({"sweep", config.string(), "--out", out.string()}, dir).status == 0);
    const Run done = run({"status", out.string()}, dir);
    CAPTURE(done.err);
    CHECK(done.err.find("s.h5: 6 jobs: 6 finished, 0 failed, 0 running, 0 interrupted, 0 left") != std::string::npos);
    CHECK(done.err.find("no sweep is running on it\n") != std::string::npos);
}

TEST_CASE("the f = 0 references run first, then the longest jobs: a sweep stopped early has every mu0") {
    const fs::path dir = scratch("schedule");
    const fs::path config = write_config(dir, [](nlohmann::json& j) { j["run"]["reference_replicas"] = 2; });
    const Run r = run({"sweep", config.string(), "--out", (dir / "s.h5").string(), "--threads", "1", "--progress",
                       "always"},
                      dir);
    CAPTURE(r.err);
    REQUIRE(r.status == 0);
    std::vector<std::string> order;  // "p=.. f=.. A=.. rK" of each finished job, in turn
    const std::regex job_line(R"(\] (p=\S+ f=\S+ A=\S+ r\d+): mu )");
    for (auto it = std::sregex_iterator(r.err.begin(), r.err.end(), job_line); it != std::sregex_iterator(); ++it)
        order.push_back((*it)[1].str());
    REQUIRE(order.size() == 8);  // 2 pressures x (2 reference replicas + 2 amplitudes)
    for (std::size_t k = 0; k < order.size(); ++k) {
        CAPTURE(order[k]);
        CHECK((order[k].find(" f=0 ") != std::string::npos) == (k < 4));
    }
    // Then the costlier pressure first (cost grows as sqrt(p)).
    CHECK(order[4].starts_with("p=4 "));
    CHECK(order[7].starts_with("p=1 "));
}

TEST_CASE("progress off a terminal: one line per finished job and the summary every interval, no carriage return") {
    const fs::path dir = scratch("progress_lines");
    const fs::path config = write_config(dir, [](nlohmann::json& j) { j["run"]["production"] = 40; });
    for (const char* mode : {"auto", "always"}) {
        CAPTURE(mode);
        const Run r = run({"sweep", config.string(), "--out", (dir / (std::string(mode) + ".h5")).string(), "--threads",
                           "1", "--progress", mode, "--progress-interval", "0.1"},
                          dir);
        CAPTURE(r.err);
        REQUIRE(r.status == 0);
        CHECK(r.err.find('\r') == std::string::npos);
        std::istringstream lines(r.err);
        std::string line;
        int job_lines = 0, summaries = 0;
        while (std::getline(lines, line)) {
            if (line.rfind("vibroshear [", 0) != 0) continue;
            if (line.find("] p=") != std::string::npos) {
                ++job_lines;
                CHECK(std::regex_search(line, std::regex(R"(\] p=[0-9.]+ f=[0-9.]+ A=[0-9.]+ r0: mu -?[0-9.e+-]+, (ok|drifting), [0-9.e+-]+ s$)")));
            }
            if (line.find("] jobs ") != std::string::npos) ++summaries;
        }
        CHECK(job_lines == 6);
        CHECK(summaries >= 2);  // at least one on the way, and the last
        CHECK(r.err.find("jobs 6/6 done, 0 running, 0 left") != std::string::npos);
        // The last line is still the sweep's summary.
        CHECK(r.err.find("vibroshear: 6 of 6 jobs finished") != std::string::npos);
    }
    const Run quiet = run({"sweep", config.string(), "--out", (dir / "never.h5").string(), "--progress", "never"}, dir);
    CHECK(quiet.err.find("vibroshear [") == std::string::npos);
}

TEST_CASE("check: an estimate of the hours, the cost per pressure, the jobs predicted to fail and why") {
    const fs::path dir = scratch("check_estimate");
    const fs::path config = write_config(dir, [](nlohmann::json& j) {
        j["grid"]["frequency"] = {0.5, 10};
        j["grid"]["amplitude"] = {2};
    });
    const Run r = run({"check", config.string(), "--threads", "1", "--ns-per-particle-step", "1000"}, dir);
    CAPTURE(r.err);
    REQUIRE(r.status == 0);
    std::smatch m;
    REQUIRE(std::regex_search(r.err, m, std::regex(R"(valid, 6 jobs, ([0-9.e+]+) particle-steps)")));
    const double steps = std::stod(m[1]);
    REQUIRE(std::regex_search(r.err, m, std::regex(R"(estimate: ([0-9.e+-]+) hours on 1 threads)")));
    CHECK(std::stod(m[1]) == doctest::Approx(steps * 1e-6 / 3600).epsilon(0.01));  // one thread: the sum
    CHECK(r.err.find("(an estimate, from --ns-per-particle-step)") != std::string::npos);
    // per pressure: p = 4 costs twice p = 1 (dt ~ 1/sqrt(p k_n) with k_n ~ p)
    CHECK(std::regex_search(r.err, std::regex(R"(\n +1 +3 +[0-9.e+]+ +33\.3 % )")));
    CHECK(std::regex_search(r.err, std::regex(R"(\n +4 +3 +[0-9.e+]+ +66\.7 % )")));
    // k_n = 1e3 p d is far too soft for f = 10, A = 2: predicted overlaps past 0.3 d
    CHECK(r.err.find("jobs predicted to fail: 3 (3 state points)") != std::string::npos);
    // (the calibrated prediction, docs/model.md (10.2): force chains, the plane's and the load's impacts)
    CHECK(r.err.find("  p=1 f=10 A=2: predicted peak overlap 8.08 d beyond the failure bound 0.3 d") != std::string::npos);
    CHECK(r.err.find("  p=4 f=0.5 A=2") == std::string::npos);  // 0.209 d: warned of, not predicted to fail
    // two threads: the longest-first schedule's end
    const Run two = run({"check", config.string(), "--threads", "2"}, dir);
    CHECK(two.err.find("hours on 2 threads") != std::string::npos);
    CHECK(two.err.find("at 20 ns per particle-step (an estimate: vibroshear bench") != std::string::npos);
    const Run tiny = run({"check", write_config(dir, [](nlohmann::json&) {}, "tiny.json").string()}, dir);
    CHECK(tiny.err.find("jobs predicted to fail: none") != std::string::npos);
}

TEST_CASE("a job that fails is recorded with its reason and the sweep carries on") {
    const fs::path dir = scratch("failure");
    const fs::path out = dir / "s.h5";
    // So soft at p = 4 that overlaps pass the bound; p = 1 is fine with stiffness 1e3.
    const fs::path config = write_config(dir, [](nlohmann::json& j) {
        j["scene"]["stiffness"] = 1e3;
        j["grid"]["pressure"] = {1, 4};
        j["scene"]["restitution"] = 0.9;
        j["grid"]["amplitude"] = {0.5, 30};
        j["grid"]["frequency"] = {1.0};
    });
    const Run r = run({"sweep", config.string(), "--out", out.string()}, dir);
    CAPTURE(r.err);
    CHECK(r.status == 2);
    CHECK(r.err.find("failed") != std::string::npos);
    CHECK(r.err.find("A=30") != std::string::npos);
    const h5::File f = h5::File::open_read(out);
    const auto status = f.open_group("jobs").open_dataset("status").read_enum();
    const auto reasons = f.open_group("jobs").open_dataset("status_reason").read_strings();
    int failed = 0, finished = 0;
    for (std::size_t k = 0; k < status.size(); ++k) {
        if (status[k] == 2) {
            ++failed;
            CHECK(!reasons[k].empty());
        } else {
            ++finished;
        }
    }
    CHECK(failed >= 1);
    CHECK(finished >= 4);
}

namespace {

// A job resumed from its first, middle and last checkpoint, each through a checkpoint
// file, ends bit for bit as the job run straight through. Returns the checkpoints.
std::vector<JobCheckpoint> check_resumes_bit_for_bit(const JobSpec& job, const std::string& file_name) {
    const auto straight = run_job(job, std::nullopt, {});
    REQUIRE(straight);
    std::vector<JobCheckpoint> checkpoints;
    JobHooks hooks;
    hooks.checkpoint = [&](const JobCheckpoint& c) { checkpoints.push_back(c); };
    REQUIRE(run_job(job, std::nullopt, hooks));
    REQUIRE(checkpoints.size() >= 3);
    for (std::size_t k : {std::size_t{0}, checkpoints.size() / 2, checkpoints.size() - 1}) {
        const auto fs_path = fs::path(VIBROSHEAR_BINARY_DIR) / "tests" / "scratch" / file_name;
        fs::create_directories(fs_path.parent_path());
        write_checkpoint(fs_path, checkpoints[k]);
        const auto resumed = run_job(job, read_checkpoint(fs_path), {});
        REQUIRE(resumed);
        CAPTURE(k);
        CHECK(resumed->steps == straight->steps);
        CHECK(resumed->series.mu == straight->series.mu);
        CHECK(resumed->series.H == straight->series.H);
        CHECK(resumed->series.power == straight->series.power);
        CHECK(resumed->series.t == straight->series.t);
    }
    return checkpoints;
}

}  // namespace

TEST_CASE("a job continued from a checkpoint ends bit for bit as one run straight through") {
    SweepConfig config = load_config(source_dir / "configs" / "tiny.json");
    check_resumes_bit_for_bit(expand_grid(config).back(), "checkpoint.bin");
}

TEST_CASE("a frictional job continued from a checkpoint file ends bit for bit as one run straight through") {
    SweepConfig config = load_config(source_dir / "configs" / "tiny.json");
    config.scene.friction = 0.5;
    const JobSpec job = expand_grid(config).back();
    REQUIRE(job.scene.friction == 0.5);
    const auto checkpoints = check_resumes_bit_for_bit(job, "frictional_checkpoint.bin");
    CHECK(!checkpoints[checkpoints.size() / 2].state.history_key.empty());  // the histories went through the file
}

TEST_CASE("the production window spans whole vibration periods") {
    SceneParams p;
    p.frequency = 0.3;
    p.amplitude = 1.0;
    RunParams r;
    r.production = 100.0;
    const Scene s = make_scene(p);
    const JobPlan plan = plan_job(s, r);
    // 30 periods of 1/0.3: within half a sample interval
    CHECK(std::abs(plan.window - 30 / 0.3) <= 0.5 * plan.steps_per_sample * plan.dt + 1e-12);
    CHECK(plan.samples == std::llround(plan.window / (plan.steps_per_sample * plan.dt)));
}

namespace {

JobSpec corner_job(double p, double f, double A, double e) {
    JobSpec job;
    job.scene.particles = 300;
    job.scene.wall_nx = 8;
    job.scene.wall_ny = 6;
    job.scene.pressure = p;
    job.scene.frequency = f;
    job.scene.amplitude = A;
    job.scene.restitution = e;
    job.run.transient = 1.0;
    job.run.production = 1.0;
    job.run.checkpoint_interval = 10.0;
    return job;
}

}  // namespace

TEST_CASE("the hard corners of the grid run without blow-up where k_n = 1e4 p keeps overlaps small") {
    // p = 100 with the strongest vibration of the study's grid (the plane moves at
    // 2 pi f A = 126 V): a head-on impact at 126 V overlaps by 126 sqrt(m_eff / k_n) =
    // 0.09 d. Restitution near 0 and near 1: nearly elastic grains keep the speed of
    // earlier impacts and can meet the plane faster than it moves, so for them only the
    // failure bound (0.3 d) is asked; damped grains stay near a single impact's overlap.
    for (auto [e, bound] : {std::pair{0.9, 0.15}, std::pair{0.05, 0.15}, std::pair{0.999, 0.3}}) {
        CAPTURE(e);
        const auto out = run_job(corner_job(100, 10, 2, e), std::nullopt, {});
        REQUIRE(out);
        CAPTURE(out->failure);
        CHECK(!out->failed);
        CHECK(out->max_overlap < bound);
        for (double mu : out->series.mu) CHECK(std::isfinite(mu));
        for (double H : out->series.H) CHECK(H > 0.0);
    }
}

TEST_CASE("frictional spheres in the hard corner (p = 100, f = 10, A = 2) run without blow-up") {
    for (double mu_p : {0.5, 2.0}) {
        CAPTURE(mu_p);
        JobSpec job = corner_job(100, 10, 2, 0.9);
        job.scene.friction = mu_p;
        const auto out = run_job(job, std::nullopt, {});
        REQUIRE(out);
        CAPTURE(out->failure);
        CHECK(!out->failed);
        CHECK(out->max_overlap < 0.15);
        for (double mu : out->series.mu) CHECK(std::isfinite(mu));
        for (double H : out->series.H) CHECK(H > 0.0);
    }
}

TEST_CASE("where k_n = 1e4 p is too soft for the vibration, the job stops with the reason, not a blow-up") {
    // p = 1, f = 10, A = 2: impacts at 126 V would overlap by 0.9 d at k_n = 1e4.
    const auto out = run_job(corner_job(1, 10, 2, 0.9), std::nullopt, {});
    REQUIRE(out);
    CHECK(out->failed);
    CHECK(out->failure.find("beyond the bound 0.3 d") != std::string::npos);
    CHECK(out->failure_time > 0.0);
    // the overlap that failed it is recorded, not only named in the reason
    CHECK(out->max_overlap > 0.3);
    // and it was predicted: check warns past scene.max_overlap
    CHECK(make_scene(corner_job(1, 10, 2, 0.9).scene).predicted_overlap > 1.0);
}

TEST_CASE("auto stiffness: k_n just large enough for the predicted peak overlap, never below the study's") {
    SceneParams s;
    s.pressure = 1;
    s.frequency = 10;
    s.amplitude = 2;
    s.auto_stiffness = true;
    s.max_overlap = 0.05;
    const double k = stiffness_for_overlap(s);
    CHECK(predicted_peak_overlap(s, k) == doctest::Approx(0.05).epsilon(1e-12));
    CHECK(k > 1e4);
    // (2 + e) v sqrt(m/k) with v = 2 pi 10 2: about 2.8e7
    CHECK(k == doctest::Approx(std::numbers::pi / 6 * std::pow(2.9 * 40 * std::numbers::pi / 0.05, 2)).epsilon(1e-3));
    const Scene scene = make_scene(s);
    CHECK(scene.k_n == k);
    // the scene reports the calibrated prediction at that k_n, whichever model chose it
    SceneParams calibrated = s;
    calibrated.overlap_model = OverlapModel::calibrated;
    CHECK(scene.predicted_overlap == predicted_peak_overlap(calibrated, k));
    CHECK(scene.dt < make_scene(SceneParams{}).dt);
    // the calibrated model with its margin: margin x prediction lands on the bound
    calibrated.overlap_margin = 1.5;
    const double kc = stiffness_for_overlap(calibrated);
    CHECK(1.5 * predicted_peak_overlap(calibrated, kc) == doctest::Approx(0.05).epsilon(1e-12));
    CHECK(make_scene(calibrated).predicted_overlap == doctest::Approx(0.05 / 1.5).epsilon(1e-12));
    // its three sources by hand: chains 173 p / k, impacts at 2.81 u and 5.15 sqrt(p) (Gamma >= 1)
    const double u = 2 * std::numbers::pi * 10 * 2, m = std::numbers::pi / 6;
    CHECK(predicted_peak_overlap(calibrated, kc) ==
          doctest::Approx(std::sqrt(std::pow(173.0 / kc, 2) + m / kc * (std::pow(2.81 * u, 2) + 5.15 * 5.15)))
              .epsilon(1e-12));
    // a gentle vibration and the plane at rest keep the study's k_n = 1e4 p d
    s.frequency = 0.1;
    s.amplitude = 0.1;
    CHECK(stiffness_for_overlap(s) == 1e4);
    s.frequency = 0;
    CHECK(make_scene(s).k_n == 1e4);
    CHECK(predicted_peak_overlap(s, 1e4) == doctest::Approx(std::sqrt(3.0) / 2 / 1e4).epsilon(1e-12));
    CHECK(make_scene(s).predicted_overlap == doctest::Approx(173.0 / 1e4).epsilon(1e-12));  // the force chains
    // the identity: auto enters it, off it leaves the identity of the plain job
    SceneParams plain;
    SceneParams with = plain;
    with.max_overlap = 0.07;  // no effect without auto
    CHECK(job_identity(plain, RunParams{}, 1) == job_identity(with, RunParams{}, 1));
    with.auto_stiffness = true;
    CHECK(job_identity(plain, RunParams{}, 1) != job_identity(with, RunParams{}, 1));
}

TEST_CASE("the p = 1 and p = 100 corners (2 pi f A = 126 V) run with auto stiffness, overlaps near the bound") {
    for (const double p : {1.0, 100.0}) {
        CAPTURE(p);
        JobSpec job = corner_job(p, 10, 2, 0.9);
        job.scene.auto_stiffness = true;
        job.run.transient = 0.5;
        job.run.production = 0.5;
        const auto out = run_job(job, std::nullopt, {});
        REQUIRE(out);
        CAPTURE(out->failure);
        CHECK(!out->failed);
        MESSAGE("p = " << p << ": k_n = " << make_scene(job.scene).k_n << ", dt = " << out->dt
                       << ", max overlap " << out->max_overlap << " d (predicted 0.05 d), " << out->steps << " steps");
        CHECK(out->max_overlap < 0.06);
        for (double mu : out->series.mu) CHECK(std::isfinite(mu));
        for (double H : out->series.H) CHECK(H > 0.0);
    }
}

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

// ---- adaptive production (run.target_error, run.max_production) ----

namespace {

// The last job of configs/tiny.json (p = 4, f = 0.5, A = 1: production 4 d/V = 2 periods),
// with adaptive production as given.
JobSpec adaptive_job(double target_error, double max_production) {
    const SweepConfig config = load_config(source_dir / "configs" / "tiny.json");
    JobSpec job = expand_grid(config).back();
    REQUIRE(job.scene.frequency == 0.5);
    job.run.target_error = target_error;
    job.run.max_production = max_production;
    return job;
}

}  // namespace

TEST_CASE("adaptive production: decisions at the base window, then every quarter of it in whole periods, to the cap") {
    JobSpec job = adaptive_job(0.01, 8.0);
    const Scene scene = make_scene(job.scene);
    const JobPlan plan = plan_job(scene, job.run);
    REQUIRE(plan.adaptive);
    // The samples of a plain job (target off) of this many periods of 2 d/V.
    const auto periods = [&](int n, const Scene& sc) {
        RunParams r = job.run;
        r.production = n / sc.params.frequency;
        r.target_error = 0;
        return plan_job(sc, r).samples;
    };
    const auto decisions_of = [](const JobPlan& p) {
        std::vector<std::int64_t> d;
        for (std::int64_t n = 0; n < p.max_samples; n = p.next_decision(n)) d.push_back(p.next_decision(n));
        return d;
    };
    CHECK(plan.samples == periods(2, scene));
    CHECK(plan.max_samples == periods(4, scene));  // the cap, 8 d/V, in whole periods
    CHECK(plan.max_total_steps() == plan.transient_steps + plan.max_samples * plan.steps_per_sample);
    // extensions of 1 period (a quarter of 2, rounded up)
    CHECK(decisions_of(plan) == std::vector<std::int64_t>{periods(2, scene), periods(3, scene), periods(4, scene)});
    CHECK(plan.next_decision(periods(3, scene) - 1) == periods(3, scene));
    CHECK(plan.next_decision(periods(3, scene)) == periods(4, scene));
    CHECK(plan.next_decision(plan.max_samples) == plan.max_samples);
    // 7 periods: extensions of 2 periods, the last one cut at the cap (14 periods)
    job.run.production = 14.0;
    job.run.max_production = 28.0;
    const JobPlan seven = plan_job(scene, job.run);
    std::vector<std::int64_t> expected;
    for (int n : {7, 9, 11, 13, 14}) expected.push_back(periods(n, scene));
    CHECK(decisions_of(seven) == expected);
    // A cap below production's window is the base window: no extension.
    job.run.max_production = 14.1;
    CHECK(decisions_of(plan_job(scene, job.run)) == std::vector<std::int64_t>{periods(7, scene)});
    // f = 0: in samples, a quarter of the base window
    job.scene.frequency = 0;
    job.scene.amplitude = 0;
    job.run.production = 4.0;
    job.run.max_production = 6.0;
    const JobPlan rest = plan_job(make_scene(job.scene), job.run);
    const std::int64_t base = rest.samples, extension = (base + 3) / 4;
    CHECK(base == std::llround(4.0 / rest.sample_time));
    CHECK(rest.max_samples == std::llround(6.0 / rest.sample_time));
    expected = {base, base + extension};
    if (base + 2 * extension < rest.max_samples) expected.push_back(base + 2 * extension);
    expected.push_back(rest.max_samples);
    CHECK(decisions_of(rest) == expected);
    // off: the cap is the base window
    job.run.target_error = 0;
    const JobPlan off = plan_job(make_scene(job.scene), job.run);
    CHECK_FALSE(off.adaptive);
    CHECK(off.max_samples == off.samples);
    CHECK(off.max_total_steps() == off.total_steps());
}

TEST_CASE("adaptive production off: the job runs its window, stopped by it, whatever max_production holds") {
    const JobSpec job = adaptive_job(0.0, 0.0);
    JobSpec other = job;
    other.run.max_production = 1e6;  // no effect while target_error is 0
    const auto a = run_job(job, std::nullopt, {});
    const auto b = run_job(other, std::nullopt, {});
    REQUIRE(a);
    REQUIRE(b);
    const JobPlan plan = plan_job(make_scene(job.scene), job.run);
    CHECK(a->production_stop == "window");
    CHECK(a->window == plan.window);
    CHECK(a->steps == plan.total_steps());
    CHECK(a->series.size() == static_cast<std::size_t>(plan.samples));
    check_same_outcome(*a, *b);
}

TEST_CASE("adaptive production: an unreachable target runs to the cap, and a job resumed in an extension ends bit for bit the same") {
    const JobSpec job = adaptive_job(1e-9, 8.0);
    const Scene scene = make_scene(job.scene);
    const JobPlan plan = plan_job(scene, job.run);
    std::vector<JobCheckpoint> checkpoints;
    JobHooks hooks;
    hooks.checkpoint = [&](const JobCheckpoint& c) { checkpoints.push_back(c); };
    std::int64_t last_total = 0;
    hooks.progress = [&](std::int64_t, std::int64_t total) { last_total = total; };
    const auto straight = run_job(job, std::nullopt, hooks);
    REQUIRE(straight);
    CAPTURE(straight->production_stop);
    CHECK(straight->production_stop.starts_with("cap reached: "));
    CHECK(straight->production_stop.find("error of mean mu") != std::string::npos);
    CHECK(straight->series.size() == static_cast<std::size_t>(plan.max_samples));
    CHECK(straight->steps == plan.max_total_steps());
    CHECK(last_total == plan.max_total_steps());  // the progress hook saw the total grow
    RunParams at_cap = job.run;
    at_cap.production = 8.0;
    at_cap.target_error = 0;
    CHECK(straight->window == plan_job(scene, at_cap).window);  // the cap in whole periods
    CHECK(std::abs(straight->window * 0.5 - 4.0) <= 0.5 * plan.sample_time * 0.5);  // 4 periods, to half a sample

    // Stopped (as by a signal) at the first checkpoint of the extensions, then resumed.
    std::vector<JobCheckpoint> extension;
    for (const auto& c : checkpoints)
        if (c.step > plan.total_steps()) extension.push_back(c);
    REQUIRE(extension.size() >= 3);
    std::atomic<bool> stop{false};
    std::optional<JobCheckpoint> saved;
    JobHooks stopping;
    stopping.stop = &stop;
    stopping.checkpoint = [&](const JobCheckpoint& c) {
        saved = c;
        if (c.step > plan.total_steps()) stop = true;
    };
    CHECK_FALSE(run_job(job, std::nullopt, stopping));
    REQUIRE(saved);
    CHECK(saved->step == extension.front().step);
    const auto fs_path = scratch("adaptive") / "checkpoint.bin";
    write_checkpoint(fs_path, *saved);
    const auto resumed = run_job(job, read_checkpoint(fs_path), {});
    REQUIRE(resumed);
    check_same_outcome(*resumed, *straight);
    // ... and from a later extension.
    for (const JobCheckpoint& c : {extension[extension.size() / 2], extension.back()}) {
        CAPTURE(c.step);
        const auto again = run_job(job, c, {});
        REQUIRE(again);
        check_same_outcome(*again, *straight);
    }
}

TEST_CASE("adaptive production: an easy target is met at the base window or the first extension") {
    const JobSpec job = adaptive_job(1.0, 16.0);
    const JobPlan plan = plan_job(make_scene(job.scene), job.run);
    const auto out = run_job(job, std::nullopt, {});
    REQUIRE(out);
    CHECK(out->production_stop == "target met");
    CAPTURE(out->series.size());
    CHECK(out->series.size() <= static_cast<std::size_t>(plan.next_decision(plan.samples)));
    CHECK(out->window == static_cast<double>(out->series.size()) * (plan.steps_per_sample * plan.dt));
    CHECK(unmet_targets(out->series, 1.0).empty());
}

TEST_CASE("adaptive production end to end: check gives the cap's cost, and a sweep killed in an extension resumes to the same file") {
    const fs::path dir = scratch("adaptive_sweep");
    // An unreachable target: every job runs its extensions to the cap, 3 x production.
    const fs::path config = write_config(dir, [](nlohmann::json& j) {
        j["run"]["production"] = 20;
        j["run"]["target_error"] = 1e-9;
        j["run"]["max_production"] = 60;
        j["run"]["checkpoint_interval"] = 0.7;
    });
    const Run check = run({"check", config.string()}, dir);
    REQUIRE(check.status == 0);
    CHECK(check.err.find(" particle-steps\n") != std::string::npos);
    CHECK(check.err.find("at most ") != std::string::npos);
    CHECK(check.err.find("if every job runs to run.max_production (60 d/V)") != std::string::npos);

    const Run reference = run({"sweep", config.string(), "--out", (dir / "reference.h5").string()}, dir);
    REQUIRE(reference.status == 0);
    {
        const h5::File f = h5::File::open_read(dir / "reference.h5");
        const h5::Group g = f.open_group("jobs");
        const auto stops = g.open_dataset("production_stop").read_strings();
        const auto windows = g.open_dataset("window").read<double>();
        REQUIRE(stops.size() == 6);
        for (std::size_t i = 0; i < stops.size(); ++i) {
            CAPTURE(stops[i]);
            CHECK(stops[i].starts_with("cap reached: "));
            CHECK(std::abs(windows[i] - 60.0) < 0.05);  // the cap, to within a sample interval
        }
    }

    // Killed (-9) as soon as a job's checkpoint lies in its extensions (past the base
    // window of 20 d/V, about 400 samples), then resumed.
    const fs::path out = dir / "killed.h5";
    const fs::path checkpoints = fs::path(out.string() + ".journal") / "checkpoints";
    const pid_t pid = spawn({"sweep", config.string(), "--out", out.string()}, dir / "killed.txt");
    bool in_extension = false;
    for (int k = 0; k < 3000 && !in_extension; ++k) {
        std::this_thread::sleep_for(std::chrono::milliseconds(5));
        std::error_code ec;
        for (const auto& e : fs::directory_iterator(checkpoints, ec)) {
            try {
                const auto c = read_checkpoint(e.path());
                if (c && c->series.size() > 410) in_extension = true;
            } catch (const std::exception&) {  // a temporary file: not yet a checkpoint
            }
        }
    }
    ::kill(pid, SIGKILL);
    CHECK(wait_for(pid) == -SIGKILL);
    CHECK(in_extension);
    const Run resumed = run({"sweep", config.string(), "--out", out.string()}, dir);
    CAPTURE(resumed.err);
    REQUIRE(resumed.status == 0);
    check_same(contents(dir / "reference.h5"), contents(out));
}

TEST_CASE("progress: a job that runs past its estimated cost (adaptive production) grows the estimate") {
    Progress p(3, 0, 300.0, 2, ProgressMode::never);
    p.started(0, 100.0);
    p.started(1, 200.0);
    p.advanced(0, 0.5);
    p.advanced(1, 1.0);
    CHECK(p.estimated_cost() == 300.0);
    p.advanced(0, 1.5);  // half its estimate again
    CHECK(p.estimated_cost() == 350.0);
    p.finished(0, false);
    CHECK(p.estimated_cost() == 350.0);
    p.finished(1, false);
    p.started(0, 0.0);
    CHECK(p.estimated_cost() == 350.0);
    CHECK(p.line().starts_with("jobs 2/3 done"));
}

TEST_CASE("run.start dilated: the placement with random velocities of the vibration's speed, no net momentum, seeded") {
    SceneParams p;
    p.particles = 400;
    p.wall_nx = 10;
    p.wall_ny = 8;
    p.stiffness = 1e3;
    p.pressure = 1;
    p.frequency = 1.0;
    p.amplitude = 0.5;  // u = pi
    System a(make_scene(p));
    const std::vector<double> x0(a.x().begin(), a.x().end());
    start_dilated(a, 42);
    double sum_sq = 0, mx = 0, my = 0, mz = 0;
    for (int i = 0; i < a.size(); ++i) {
        sum_sq += a.vx()[i] * a.vx()[i] + a.vy()[i] * a.vy()[i] + a.vz()[i] * a.vz()[i];
        mx += a.vx()[i], my += a.vy()[i], mz += a.vz()[i];
    }
    const double rms = std::sqrt(sum_sq / (3.0 * a.size()));
    CHECK(rms == doctest::Approx(std::numbers::pi).epsilon(0.1));
    CHECK(std::abs(mx) < 1e-9);
    CHECK(std::abs(my) < 1e-9);
    CHECK(std::abs(mz) < 1e-9);
    CHECK(std::equal(x0.begin(), x0.end(), a.x().begin()));  // the placement is kept
    // The same seed gives the same velocities; another seed others.
    System b(make_scene(p)), c(make_scene(p));
    start_dilated(b, 42);
    start_dilated(c, 43);
    CHECK(std::equal(a.vx().begin(), a.vx().end(), b.vx().begin()));
    CHECK_FALSE(std::equal(a.vx().begin(), a.vx().end(), c.vx().begin()));
    // A dilated sweep runs end to end and records its start in /jobs and /points.
    const fs::path dir = scratch("dilated");
    const fs::path config = write_config(dir, [](nlohmann::json& j) { j["run"]["start"] = "dilated"; });
    const Run r = run({"sweep", config.string(), "--out", (dir / "d.h5").string(), "--threads", "2"}, dir);
    CAPTURE(r.err);
    REQUIRE(r.status == 0);
    const auto got = contents(dir / "d.h5");
    CHECK(got.at("/jobs/start").find("dense") == std::string::npos);
    CHECK(got.at("/points/start").rfind("dilated;", 0) == 0);
}

TEST_CASE("sweep's first lines at once: jobs, threads, estimated hours and check's warnings - the time line with --verbose") {
    const fs::path dir = scratch("first_line");
    // check's config of predicted failures: k_n = 1e3 p d is far too soft for f = 10, A = 2
    const fs::path config = write_config(dir, [](nlohmann::json& j) {
        j["grid"]["frequency"] = {0.5, 10};
        j["grid"]["amplitude"] = {2};
    });
    const Run r = run({"sweep", config.string(), "--out", (dir / "s.h5").string(), "--threads", "1"}, dir);
    CAPTURE(r.err);
    CHECK(r.status == 2);  // the predicted failures did fail
    std::smatch m;
    // the very first line, before any job ran
    REQUIRE(std::regex_search(r.err, m, std::regex(R"(^vibroshear: 6 jobs on 1 threads: an estimated ([0-9.e+-]+) hours \(([0-9.e+-]+) s\), ([0-9.e+-]+) core-hours, at 20 ns per particle-step \(as vibroshear check estimates)")));
    const Run check = run({"check", config.string(), "--threads", "1"}, dir);
    std::smatch c;
    REQUIRE(std::regex_search(check.err, c, std::regex(R"(estimate: ([0-9.e+-]+) hours on 1 threads)")));
    CHECK(std::stod(m[1]) == doctest::Approx(std::stod(c[1])).epsilon(0.01));  // check's estimate
    CHECK(std::stod(m[2]) == doctest::Approx(std::stod(c[1]) * 3600).epsilon(0.02));
    const std::size_t first_job = r.err.find("vibroshear [");
    REQUIRE(first_job != std::string::npos);
    const std::string start = r.err.substr(0, first_job);
    // (the calibrated predictions: at k_n = 1e3 p d even the references' force chains pass 0.05 d)
    CHECK(start.find("vibroshear: warning: 6 jobs to run have a predicted peak overlap past scene.max_overlap (0.05 d)") !=
          std::string::npos);
    CHECK(start.find("vibroshear: warning: 3 jobs predicted to fail (3 state points):\nvibroshear:   p=1 f=0.5 A=2: "
                     "predicted peak overlap 0.455 d beyond the failure bound 0.3 d") != std::string::npos);
    CHECK(start.find("\nvibroshear:   p=1 f=10 A=2: predicted peak overlap 8.08 d beyond the failure bound 0.3 d (stiffness "
                     "1000; raise scene.stiffness or set it to \"auto\")\n") != std::string::npos);
    CHECK(r.err.find("time:") == std::string::npos);  // the time breakdown only with --verbose
    // the last line says what drifting means, lest a first sweep look broken
    CHECK(std::regex_search(r.err, std::regex(R"(\nvibroshear: 4 of 6 jobs finished, [1-4] not steady \(flagged drifting: mu or H )"
                                              R"(trends over the window by more than analysis.drift_sigmas errors of the trend, each )"
                                              R"(reason in /jobs/status_reason; kept, with errors widened by the trend; often the )"
                                              R"(layer's slow fluctuations rather than an unfinished transient\), 2 failed)")));
    // resumed: what is left to run
    const Run again = run({"sweep", config.string(), "--out", (dir / "s.h5").string(), "--threads", "1", "--verbose"}, dir);
    CHECK(again.err.rfind("vibroshear: 6 jobs (6 done in an earlier run, 0 to run) on 1 threads: an estimated 0 hours", 0) == 0);
    CHECK(again.err.find("warning") == std::string::npos);  // nothing left to warn of
    // tiny.json: no warning of overlaps on the first lines
    const Run plain = run({"sweep", write_config(dir, [](nlohmann::json& j) { j["scene"]["stiffness"] = "auto"; }, "auto.json").string(),
                           "--out", (dir / "auto.h5").string(), "--threads", "2", "--verbose"}, dir);
    CAPTURE(plain.err);
    CHECK(plain.status == 0);
    CHECK(plain.err.rfind("vibroshear: 6 jobs on 2 threads: an estimated ", 0) == 0);
    CHECK(plain.err.find("warning") == std::string::npos);
    CHECK(plain.err.find("vibroshear: time: ") != std::string::npos);
}

TEST_CASE("progress off a terminal: the first summary within a minute, then every --progress-interval") {
    CHECK(first_summary_delay(300) == 60);
    CHECK(first_summary_delay(30) == 30);
    CHECK(first_summary_delay(0.1) == 0.1);
}

TEST_CASE("configs/quick.json, the first sweep a user runs, is clean: no overlap warning, no job predicted to fail") {
    const fs::path dir = scratch("quick_clean");
    const Run r = run({"check", (source_dir / "configs" / "quick.json").string(), "--threads", "2"}, dir);
    CAPTURE(r.err);
    REQUIRE(r.status == 0);
    CHECK(r.err.find("valid, 18 jobs") != std::string::npos);
    CHECK(r.err.find("warning") == std::string::npos);
    CHECK(r.err.find("WARNING") == std::string::npos);
    CHECK(r.err.find("jobs predicted to fail: none") != std::string::npos);
    // minutes on 2 cores, as the README says
    std::smatch m;
    REQUIRE(std::regex_search(r.err, m, std::regex(R"(estimate: ([0-9.e+-]+) hours on 2 threads)")));
    CHECK(std::stod(m[1]) * 60 > 1.0);
    CHECK(std::stod(m[1]) * 60 < 5.0);  // at the bench's 20 ns; it ran in 203 s of CPU: about 1.7 minutes on 2 free cores
}
