// Beyond one workstation (sweep/cluster/distributed.hpp, sweep/cluster/merge.hpp, docs/cluster.md): shards
// merged equal the plain sweep; the shards' configs must agree; a missing job is reported
// and the plain command completes it; under mpirun the file is the plain sweep's, also
// after the whole MPI job is killed and run again. Everything on configs/tiny.json.
#include <doctest/doctest.h>

#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <set>
#include <sstream>
#include <thread>

#include "sweep/config/config.hpp"
#include "sweep/cluster/distributed.hpp"
#include "sweep/plan/grid.hpp"
#include "sweep/io/h5.hpp"
#include "sweep/run/sweep.hpp"

#include "cli_helpers.hpp"

namespace fs = std::filesystem;
using namespace vibroshear;
using vibroshear::testing::check_same;
using vibroshear::testing::contents;
using vibroshear::testing::slurp;
using vibroshear::testing::write_config;

namespace {

const fs::path source_dir = VIBROSHEAR_SOURCE_DIR;
const fs::path executable = fs::path(VIBROSHEAR_BINARY_DIR) / "vibroshear";
const fs::path tiny = source_dir / "configs" / "tiny.json";

fs::path scratch(const std::string& name) {
    const fs::path dir = fs::path(VIBROSHEAR_BINARY_DIR) / "tests" / "scratch" / ("distributed_" + name);
    fs::remove_all(dir);
    fs::create_directories(dir);
    return dir;
}

pid_t spawn(const std::string& program, const std::vector<std::string>& args, const fs::path& err_file) {
    const pid_t pid = ::fork();
    if (pid == 0) {
        ::setpgid(0, 0);
        std::vector<std::string> copy = args;
        std::string exe = program.empty() ? executable.string() : program;
        std::vector<char*> argv{exe.data()};
        for (auto& a : copy) argv.push_back(a.data());
        argv.push_back(nullptr);
        const int fd = ::open(err_file.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
        ::dup2(fd, 2);
        ::dup2(fd, 1);
        ::execvp(exe.c_str(), argv.data());
        ::_exit(127);
    }
    ::setpgid(pid, pid);
    return pid;
}
int wait_for(pid_t pid) {
    int st = 0;
    ::waitpid(pid, &st, 0);
    return WIFEXITED(st) ? WEXITSTATUS(st) : -WTERMSIG(st);
}
// As wait_for, but gives up after `seconds`: then kills the process and everything below it
// (a hung MPI job must not hang the test suite) and returns -1000.
int wait_at_most(pid_t pid, int seconds);

struct Run {
    int status = 0;
    std::string err;
};
Run run(const std::vector<std::string>& args, const fs::path& dir, const std::string& program = {}) {
    const fs::path err = dir / "stderr.txt";
    Run r;
    r.status = wait_for(spawn(program, args, err));
    r.err = slurp(err);
    return r;
}

int count_records(const fs::path& results) {
    int n = 0;
    for (const auto& e : fs::directory_iterator(fs::path(results.string() + ".journal") / "jobs"))
        n += e.path().extension() == ".h5";
    return n;
}

// Every process below `root` (from /proc: ranks, and whatever mpirun started).
std::vector<pid_t> descendants(pid_t root) {
    std::multimap<pid_t, pid_t> children;
    for (const auto& e : fs::directory_iterator("/proc")) {
        const std::string name = e.path().filename().string();
        if (name.find_first_not_of("0123456789") != std::string::npos) continue;
        const std::string stat = slurp(e.path() / "stat");
        const auto close = stat.rfind(')');
        if (close == std::string::npos) continue;
        std::istringstream rest(stat.substr(close + 1));
        std::string state;
        pid_t ppid = 0;
        rest >> state >> ppid;
        children.emplace(ppid, static_cast<pid_t>(std::stol(name)));
    }
    std::vector<pid_t> out, todo{root};
    while (!todo.empty()) {
        const pid_t p = todo.back();
        todo.pop_back();
        for (auto [a, b] = children.equal_range(p); a != b; ++a) out.push_back(a->second), todo.push_back(a->second);
    }
    return out;
}

int wait_at_most(pid_t pid, int seconds) {
    const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(seconds);
    while (std::chrono::steady_clock::now() < until) {
        int st = 0;
        if (::waitpid(pid, &st, WNOHANG) == pid) return WIFEXITED(st) ? WEXITSTATUS(st) : -WTERMSIG(st);
        std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    const std::vector<pid_t> below = descendants(pid);
    ::kill(pid, SIGKILL);
    for (pid_t p : below) ::kill(p, SIGKILL);
    wait_for(pid);
    return -1000;
}

// mpirun on the PATH, when the build has MPI; empty otherwise (the MPI tests then skip).
std::string find_mpirun() {
    if (!built_with_mpi()) return {};
    for (const char* dir : {"/usr/bin", "/usr/local/bin"})
        if (fs::exists(fs::path(dir) / "mpirun")) return (fs::path(dir) / "mpirun").string();
    return {};
}
std::vector<std::string> mpirun_args(int ranks, std::vector<std::string> rest) {
    std::vector<std::string> a{"--oversubscribe", "--allow-run-as-root", "--bind-to", "none", "-np",
                               std::to_string(ranks), executable.string()};
    a.insert(a.end(), rest.begin(), rest.end());
    return a;
}

}  // namespace

TEST_CASE("shares: --shard I/N parses, and shards partition the jobs by cost, deterministically") {
    CHECK(parse_shard("2/3").index == 2);
    CHECK(parse_shard("2/3").count == 3);
    CHECK_THROWS_WITH_AS(parse_shard("0/3"), doctest::Contains("I runs from 1 to N"), std::invalid_argument);
    CHECK_THROWS_WITH_AS(parse_shard("4/3"), doctest::Contains("I runs from 1 to N"), std::invalid_argument);
    CHECK_THROWS_AS(parse_shard("3"), std::invalid_argument);
    CHECK_THROWS_AS(parse_shard("a/b"), std::invalid_argument);

    const SweepConfig config = load_config(tiny);
    const auto jobs = expand_grid(config);
    for (int n : {1, 2, 3, 4, 7}) {
        CAPTURE(n);
        std::set<std::uint64_t> seen;
        std::size_t total = 0;
        double most = 0, least = 1e300;
        for (int i = 1; i <= n; ++i) {
            const auto share = shard_jobs(jobs, Shard{i, n});
            total += share.size();
            double cost = 0;
            for (const auto& j : share) seen.insert(j.id), cost += job_cost(j);
            most = std::max(most, cost), least = std::min(least, cost);
        }
        CHECK(total == jobs.size());  // each job in exactly one shard
        CHECK(seen.size() == jobs.size());
        if (n <= 3) CHECK(least > 0);  // 6 jobs: nobody idle
    }
    // Greedy longest-processing-time: the 6 tiny jobs (two pressures, costs as sqrt(p)) in 3
    // shards get one heavy and one light each.
    const auto of = shard_assignment(jobs, 3);
    CHECK(of == shard_assignment(jobs, 3));
    std::map<int, int> per;
    for (int s : of) ++per[s];
    CHECK(per == std::map<int, int>{{1, 2}, {2, 2}, {3, 2}});
}

TEST_CASE("3 shards merged give the plain sweep's file, and the plain command finds it finished") {
    const fs::path dir = scratch("merge");
    const fs::path plain = dir / "plain.h5", merged = dir / "merged.h5";
    REQUIRE(run({"sweep", tiny.string(), "--out", plain.string(), "--progress", "never"}, dir).status == 0);
    std::vector<std::string> merge_args{"merge", merged.string()};
    for (int i = 1; i <= 3; ++i) {
        const fs::path shard = dir / ("shard" + std::to_string(i) + ".h5");
        const Run r = run({"sweep", tiny.string(), "--out", shard.string(), "--shard", std::to_string(i) + "/3",
                           "--threads", "1", "--progress", "never"},
                          dir);
        CAPTURE(r.err);
        REQUIRE(r.status == 0);
        CHECK(r.err.find("2 of 2 jobs finished") != std::string::npos);
        // The shard's journal records its share; the same shard resumes, another is refused.
        const std::string cfg = slurp(fs::path(shard.string() + ".journal") / "config.json");
        CHECK(cfg.find("\"shard\": \"" + std::to_string(i) + "/3\"") != std::string::npos);
        merge_args.push_back(shard.string());
    }
    const Run other = run({"sweep", tiny.string(), "--out", (dir / "shard1.h5").string(), "--shard", "2/3"}, dir);
    CHECK(other.status == 1);
    CHECK(other.err.find("shard") != std::string::npos);

    const Run m = run(merge_args, dir);
    CAPTURE(m.err);
    REQUIRE(m.status == 0);
    CHECK(m.err.find("6 of 6 jobs finished (6 records copied") != std::string::npos);
    check_same(contents(plain), contents(merged));
    CHECK(slurp(dir / "plain.h5.journal" / "config.json") == slurp(dir / "merged.h5.journal" / "config.json"));
    CHECK(count_records(merged) == 6);

    // The plain command on the merged file: nothing to run, the same file.
    const Run again = run({"sweep", tiny.string(), "--out", merged.string(), "--progress", "never"}, dir);
    CAPTURE(again.err);
    CHECK(again.status == 0);
    CHECK(again.err.find("6 from an earlier run") != std::string::npos);
    check_same(contents(plain), contents(merged));
    // Merging again changes nothing.
    const Run twice = run(merge_args, dir);
    CHECK(twice.status == 0);
    CHECK(twice.err.find("0 records copied from the shards, 6 already merged") != std::string::npos);
}

TEST_CASE("adaptive: 2 shards (each owning whole pressures) merged give the plain sweep's file") {
    const fs::path dir = scratch("merge_adaptive");
    const fs::path config = write_config(dir, [](nlohmann::json& j) { vibroshear::testing::make_adaptive(j, {1, 4}); });
    const fs::path plain = dir / "plain.h5", merged = dir / "merged.h5";
    REQUIRE(run({"sweep", config.string(), "--out", plain.string(), "--progress", "never"}, dir).status == 0);
    std::vector<std::string> merge_args{"merge", merged.string()};
    std::set<double> pressures_seen;
    for (int i = 1; i <= 2; ++i) {
        const fs::path shard = dir / ("shard" + std::to_string(i) + ".h5");
        const Run r = run({"sweep", config.string(), "--out", shard.string(), "--shard", std::to_string(i) + "/2",
                           "--threads", "2", "--progress", "never"},
                          dir);
        CAPTURE(r.err);
        REQUIRE(r.status == 0);
        // A shard holds one whole pressure: its reference and every point of it.
        const h5::File f = h5::File::open_read(shard);
        const auto p = f.open_group("jobs").open_dataset("p").read<double>();
        REQUIRE_FALSE(p.empty());
        CHECK(std::all_of(p.begin(), p.end(), [&](double x) { return x == p.front(); }));
        CHECK(pressures_seen.insert(p.front()).second);
        // status of a whole shard: its own plan is complete (the other shard's jobs are not
        // in its journal and do not count).
        const Run status = run({"status", shard.string()}, dir);
        REQUIRE(status.status == 0);
        CAPTURE(status.err);
        CHECK(status.err.find("no round adds more: the plan is complete") != std::string::npos);
        merge_args.push_back(shard.string());
    }
    const Run m = run(merge_args, dir);
    CAPTURE(m.err);
    REQUIRE(m.status == 0);
    check_same(contents(plain), contents(merged));
}

TEST_CASE("adaptive: mpirun -np 3 writes the plain sweep's file (later rounds' jobs made on the workers)") {
    const std::string mpirun = find_mpirun();
    if (mpirun.empty()) {
        const std::string why = built_with_mpi() ? "skipped: mpirun not found" : "skipped: built without MPI (VIBROSHEAR_MPI=OFF)";
        MESSAGE(why);
        return;
    }
    const fs::path dir = scratch("mpi_adaptive");
    const fs::path config = write_config(dir, [](nlohmann::json& j) { vibroshear::testing::make_adaptive(j); });
    const fs::path plain = dir / "plain.h5", mpi = dir / "mpi.h5";
    REQUIRE(run({"sweep", config.string(), "--out", plain.string(), "--progress", "never"}, dir).status == 0);
    const Run r = run(mpirun_args(3, {"sweep", config.string(), "--out", mpi.string(), "--threads", "1",
                                      "--progress", "never"}),
                      dir, mpirun);
    CAPTURE(r.err);
    REQUIRE(r.status == 0);
    check_same(contents(plain), contents(mpi));
}

TEST_CASE("merge refuses shards of different sweeps, naming the difference - reports missing jobs") {
    const fs::path dir = scratch("merge_refuse");
    const fs::path other = write_config(dir, [](nlohmann::json& j) { j["seed"] = 2; });
    REQUIRE(run({"sweep", tiny.string(), "--out", (dir / "a.h5").string(), "--shard", "1/2"}, dir).status == 0);
    REQUIRE(run({"sweep", other.string(), "--out", (dir / "b.h5").string(), "--shard", "2/2"}, dir).status == 0);
    const Run r = run({"merge", (dir / "m.h5").string(), (dir / "a.h5").string(), (dir / "b.h5").string()}, dir);
    CAPTURE(r.err);
    CHECK(r.status == 1);
    CHECK(r.err.find("another config") != std::string::npos);
    CHECK(r.err.find("seed: 1 -> 2") != std::string::npos);
    CHECK(!fs::exists(dir / "m.h5"));

    const Run none = run({"merge", (dir / "m.h5").string(), (dir / "nothing.h5").string()}, dir);
    CHECK(none.status == 1);
    CHECK(none.err.find("has no journal") != std::string::npos);

    // One shard of two: the file holds its jobs, the others are named, exit 3; the plain
    // command then runs only those and gives the plain sweep's file.
    const Run half = run({"merge", (dir / "m.h5").string(), (dir / "a.h5").string()}, dir);
    CAPTURE(half.err);
    CHECK(half.status == 3);
    CHECK(half.err.find("missing: p=") != std::string::npos);
    CHECK(half.err.find("(shard 2/2)") != std::string::npos);
    const int had = count_records(dir / "m.h5");
    CHECK(had > 0);
    CHECK(had < 6);
    const Run rest = run({"sweep", tiny.string(), "--out", (dir / "m.h5").string(), "--progress", "never"}, dir);
    CAPTURE(rest.err);
    CHECK(rest.status == 0);
    CHECK(rest.err.find("(" + std::to_string(had) + " from an earlier run)") != std::string::npos);
    REQUIRE(run({"sweep", tiny.string(), "--out", (dir / "plain.h5").string()}, dir).status == 0);
    check_same(contents(dir / "plain.h5"), contents(dir / "m.h5"));
}

TEST_CASE("mpirun -np 3 writes the plain sweep's file") {
    const std::string mpirun = find_mpirun();
    if (mpirun.empty()) {
        const std::string why = built_with_mpi() ? "skipped: mpirun not found" : "skipped: built without MPI (VIBROSHEAR_MPI=OFF)";
        MESSAGE(why);
        return;
    }
    const fs::path dir = scratch("mpi");
    const fs::path plain = dir / "plain.h5", mpi = dir / "mpi.h5";
    REQUIRE(run({"sweep", tiny.string(), "--out", plain.string(), "--progress", "never"}, dir).status == 0);
    const Run r = run(mpirun_args(3, {"sweep", tiny.string(), "--out", mpi.string(), "--threads", "1",
                                      "--progress", "never"}),
                      dir, mpirun);
    CAPTURE(r.err);
    REQUIRE(r.status == 0);
    CHECK(r.err.find("3 ranks, 3 job slots") != std::string::npos);
    CHECK(r.err.find("6 of 6 jobs finished") != std::string::npos);
    check_same(contents(plain), contents(mpi));
    CHECK(slurp(dir / "plain.h5.journal" / "config.json") == slurp(dir / "mpi.h5.journal" / "config.json"));
}

TEST_CASE("a killed MPI job resumes: mpirun and its ranks killed with SIGKILL, run again, the plain file") {
    const std::string mpirun = find_mpirun();
    if (mpirun.empty()) {
        const std::string why = built_with_mpi() ? "skipped: mpirun not found" : "skipped: built without MPI (VIBROSHEAR_MPI=OFF)";
        MESSAGE(why);
        return;
    }
    const fs::path dir = scratch("mpi_kill");
    // Long enough to be killed with jobs running and checkpoints written (a few seconds).
    const fs::path config = write_config(dir, [](nlohmann::json& j) {
        j["run"]["production"] = 30;
        j["run"]["checkpoint_interval"] = 0.5;
    });
    const fs::path out = dir / "mpi.h5";
    const std::vector<std::string> args = mpirun_args(3, {"sweep", config.string(), "--out", out.string(),
                                                          "--threads", "1", "--progress", "never"});
    const pid_t pid = spawn(mpirun, args, dir / "killed.txt");
    // Until the first checkpoint of some job is on disk, then a little longer.
    const fs::path checkpoints = fs::path(out.string() + ".journal") / "checkpoints";
    const auto start = std::chrono::steady_clock::now();
    bool any = false;
    while (!any && std::chrono::steady_clock::now() - start < std::chrono::seconds(60)) {
        std::this_thread::sleep_for(std::chrono::milliseconds(50));
        std::error_code ec;
        for (const auto& e : fs::directory_iterator(checkpoints, ec)) any = any || e.path().extension() != ".tmp";
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(300));
    // mpirun and every rank at once (the ranks are in process groups of their own): as
    // scancel or a power cut would.
    const std::vector<pid_t> below = descendants(pid);
    ::kill(pid, SIGKILL);
    for (pid_t p : below) ::kill(p, SIGKILL);
    const int killed = wait_for(pid);
    CAPTURE(slurp(dir / "killed.txt"));
    CHECK(any);
    const int records = count_records(out);
    const std::string state = "killed (status " + std::to_string(killed) + ") with " + std::to_string(records) + " of 6 jobs recorded";
    MESSAGE(state);
    CHECK(records < 6);
    const Run again = run(args, dir, mpirun);
    CAPTURE(again.err);
    REQUIRE(again.status == 0);
    CHECK(again.err.find("6 of 6 jobs finished") != std::string::npos);
    REQUIRE(run({"sweep", config.string(), "--out", (dir / "plain.h5").string(), "--progress", "never"}, dir).status ==
            0);
    check_same(contents(dir / "plain.h5"), contents(out));
}

TEST_CASE("a rank that dies: the others finish its jobs from its checkpoints (mpirun --enable-recovery)") {
    const std::string mpirun = find_mpirun();
    if (mpirun.empty()) {
        const std::string why = built_with_mpi() ? "skipped: mpirun not found" : "skipped: built without MPI (VIBROSHEAR_MPI=OFF)";
        MESSAGE(why);
        return;
    }
    const fs::path dir = scratch("mpi_rank_dies");
    const fs::path config = write_config(dir, [](nlohmann::json& j) {
        j["run"]["production"] = 30;
        j["run"]["checkpoint_interval"] = 0.5;
    });
    const fs::path out = dir / "mpi.h5";
    // Without --enable-recovery OpenMPI ends the whole job when a rank dies (then a rerun
    // resumes, as above); with it the others go on, and rank 0 drops the silent rank after
    // VIBROSHEAR_MPI_TIMEOUT seconds.
    std::vector<std::string> args{"--enable-recovery", "-x", "VIBROSHEAR_MPI_TIMEOUT=5"};
    for (const auto& a : mpirun_args(3, {"sweep", config.string(), "--out", out.string(), "--threads", "1",
                                         "--progress", "never"}))
        args.push_back(a);
    const pid_t pid = spawn(mpirun, args, dir / "run.txt");
    const fs::path checkpoints = fs::path(out.string() + ".journal") / "checkpoints";
    const auto start = std::chrono::steady_clock::now();
    pid_t victim = 0;
    while (victim == 0 && std::chrono::steady_clock::now() - start < std::chrono::seconds(60)) {
        std::this_thread::sleep_for(std::chrono::milliseconds(50));
        std::error_code ec;
        bool any = false;
        for (const auto& e : fs::directory_iterator(checkpoints, ec)) any = any || e.path().extension() != ".tmp";
        if (!any) continue;
        for (pid_t p : descendants(pid)) {
            std::string env = slurp(fs::path("/proc") / std::to_string(p) / "environ");
            std::replace(env.begin(), env.end(), '\0', '\n');
            if (env.find("\nOMPI_COMM_WORLD_RANK=1\n") != std::string::npos) victim = p;
        }
    }
    REQUIRE(victim != 0);
    ::kill(victim, SIGKILL);
    const int status = wait_at_most(pid, 180);  // -1000: it hung (and was killed)
    const std::string err = slurp(dir / "run.txt");
    CAPTURE(err);
    CHECK(status == 0);
    CHECK(err.find("MPI rank 1 lost") != std::string::npos);
    CHECK(err.find("6 of 6 jobs finished") != std::string::npos);
    REQUIRE(run({"sweep", config.string(), "--out", (dir / "plain.h5").string(), "--progress", "never"}, dir).status ==
            0);
    check_same(contents(dir / "plain.h5"), contents(out));
}
