// What sweep, check and status tell the user: sweep's first lines (jobs, threads, the
// estimate, check's warnings), progress off a terminal, where the time went, check's
// estimate and the jobs it predicts to fail, status while a sweep runs and after; the
// order the jobs run in; configs/quick.json checked clean.
#include <doctest/doctest.h>

#include <signal.h>

#include <chrono>
#include <filesystem>
#include <regex>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "sweep/config/config.hpp"
#include "sweep/plan/grid.hpp"
#include "sweep/run/journal.hpp"
#include "sweep/run/preflight.hpp"
#include "sweep/run/progress.hpp"

#include "cli_helpers.hpp"
#include "sweep_helpers.hpp"

namespace fs = std::filesystem;
using namespace vibroshear;

using namespace vibroshear::testing;
using namespace vibroshear::testing::sweep_tests;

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
    REQUIRE(std::regex_search(r.err, m, std::regex(R"(^vibroshear: 6 jobs on 1 thread: an estimated ([0-9.e+-]+) hours \(([0-9.e+-]+) s\), ([0-9.e+-]+) core-hours, at 20 ns per particle-step \(as vibroshear check estimates)")));
    const Run check = run({"check", config.string(), "--threads", "1"}, dir);
    std::smatch c;
    REQUIRE(std::regex_search(check.err, c, std::regex(R"(estimate: ([0-9.e+-]+) hours on 1 thread )")));
    CHECK(std::stod(m[1]) == doctest::Approx(std::stod(c[1])).epsilon(0.01));  // check's estimate
    CHECK(std::stod(m[2]) == doctest::Approx(std::stod(c[1]) * 3600).epsilon(0.02));
    const std::size_t first_job = r.err.find("vibroshear [");
    REQUIRE(first_job != std::string::npos);
    const std::string start = r.err.substr(0, first_job);
    // (the calibrated predictions: at k_n = 1e3 p d even the references' force chains pass 0.05 d)
    CHECK(start.find("vibroshear: warning: 6 jobs to run have a predicted peak overlap past scene.max_overlap (0.05 d)") !=
          std::string::npos);
    CHECK(start.find("vibroshear: warning: 3 jobs predicted to fail (3 state points):\nvibroshear:   p=1 f=0.5 A=2: "
                     "predicted peak overlap 0.468 d beyond the failure bound 0.3 d") != std::string::npos);
    CHECK(start.find("\nvibroshear:   p=1 f=10 A=2: predicted peak overlap 8.74 d beyond the failure bound 0.3 d (stiffness "
                     "1000; raise scene.stiffness or set it to \"auto\")\n") != std::string::npos);
    CHECK(r.err.find("time:") == std::string::npos);  // the time breakdown only with --verbose
    // the last line says what drifting means, lest a first sweep look broken
    CHECK(std::regex_search(r.err, std::regex(R"(\nvibroshear: 4 of 6 jobs finished, [1-4] not steady \(flagged drifting: mu or H )"
                                              R"(trends over the window by more than analysis.drift_sigmas errors of the trend, each )"
                                              R"(reason in /jobs/status_reason; kept, with errors widened by the trend; often the )"
                                              R"(layer's slow fluctuations rather than an unfinished transient\), 2 failed)")));
    // resumed: what is left to run
    const Run again = run({"sweep", config.string(), "--out", (dir / "s.h5").string(), "--threads", "1", "--verbose"}, dir);
    CHECK(again.err.rfind("vibroshear: 6 jobs (6 done in an earlier run, 0 to run) on 1 thread: an estimated 0 hours", 0) == 0);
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

TEST_CASE("progress off a terminal: the first summary within a minute, then every --progress-interval") {
    CHECK(first_summary_delay(300) == 60);
    CHECK(first_summary_delay(30) == 30);
    CHECK(first_summary_delay(0.1) == 0.1);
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
    REQUIRE(std::regex_search(r.err, m, std::regex(R"(estimate: ([0-9.e+-]+) hours on 1 thread )")));
    CHECK(std::stod(m[1]) == doctest::Approx(steps * 1e-6 / 3600).epsilon(0.01));  // one thread: the sum
    CHECK(r.err.find("(an estimate, from --ns-per-particle-step)") != std::string::npos);
    // per pressure: p = 4 costs twice p = 1 (dt ~ 1/sqrt(p k_n) with k_n ~ p)
    CHECK(std::regex_search(r.err, std::regex(R"(\n +1 +3 +[0-9.e+]+ +33\.3 % )")));
    CHECK(std::regex_search(r.err, std::regex(R"(\n +4 +3 +[0-9.e+]+ +66\.7 % )")));
    // k_n = 1e3 p d is far too soft for f = 10, A = 2: predicted overlaps past 0.3 d
    CHECK(r.err.find("jobs predicted to fail: 3 (3 state points)") != std::string::npos);
    // (calibrated_flow's prediction, docs/model.md (10.2b): force chains, the plane's and the load's
    // impacts; at Gamma = 7.9e3 the load's term has faded: sqrt((168/1e3)^2 + (pi/6) (3.04 u)^2 / 1e3))
    CHECK(r.err.find("  p=1 f=10 A=2: predicted peak overlap 8.74 d beyond the failure bound 0.3 d") != std::string::npos);
    CHECK(r.err.find("  p=4 f=0.5 A=2") == std::string::npos);  // 0.279 d: warned of, not predicted to fail
    // two threads: the longest-first schedule's end
    const Run two = run({"check", config.string(), "--threads", "2"}, dir);
    CHECK(two.err.find("hours on 2 threads") != std::string::npos);
    CHECK(two.err.find("at 20 ns per particle-step (an estimate: vibroshear bench") != std::string::npos);
    const Run tiny = run({"check", write_config(dir, [](nlohmann::json&) {}, "tiny.json").string()}, dir);
    CHECK(tiny.err.find("jobs predicted to fail: none") != std::string::npos);
}

TEST_CASE("check and sweep: a note on the auto-stiffness points where the overlap prediction is known to miss") {
    const fs::path dir = scratch("check_flow_overlap");
    // Gamma = A (2 pi f)^2 / p: f = 0.1, A = 1 at p = 1 is 0.39; f = 0.5 is 9.9.
    const auto config = [&dir](const char* name, const char* margin) {
        return write_config(dir, [margin](nlohmann::json& j) {
            j["scene"]["stiffness"] = "auto";
            if (margin) j["scene"]["overlap_margin"] = std::stod(margin);
            j["grid"]["pressure"] = {1};
            j["grid"]["frequency"] = {0.1, 0.5};
            j["grid"]["amplitude"] = {1};
        }, name);
    };
    const Run r = run({"check", config("auto.json", nullptr).string()}, dir);
    CAPTURE(r.err);
    REQUIRE(r.status == 0);
    // p = 1, A = 1: Gamma 0.39 (in the band [0.15, 4.5]) and 9.9 (past it)
    CHECK(r.err.find("vibroshear: note: 1 state point lies at 0.15 <= Gamma <= 4.5, where the calibrated_flow prediction "
                     "of the peak overlap is known to miss") != std::string::npos);
    CHECK(r.err.find("with overlap_margin 1.5 some of their jobs may pass scene.max_overlap (0.05 d) and end flagged "
                     "overlap_exceeded; an overlap_margin of 2.8 would have held every one measured") != std::string::npos);
    // the older calibrated model has its own largest miss
    const Run older = run({"check", write_config(dir, [](nlohmann::json& j) {
                               j["scene"]["stiffness"] = "auto";
                               j["scene"]["overlap_model"] = "calibrated";
                               j["grid"]["pressure"] = {1};
                               j["grid"]["frequency"] = {0.1, 0.5};
                               j["grid"]["amplitude"] = {1};
                           }, "older.json").string()},
                          dir);
    REQUIRE(older.status == 0);
    CAPTURE(older.err);
    CHECK(older.err.find("vibroshear: note: 1 state point lies at 0.15 <= Gamma <= 4.5, where the calibrated prediction")
          != std::string::npos);
    CHECK(older.err.find("an overlap_margin of 3.3 would have held every one measured") != std::string::npos);
    // a margin past the largest miss, or a fixed stiffness: no note
    const Run wide = run({"check", config("wide.json", "3").string()}, dir);
    REQUIRE(wide.status == 0);
    CHECK(wide.err.find("vibroshear: note:") == std::string::npos);
    const Run fixed = run({"check", write_config(dir, [](nlohmann::json& j) {
                               j["grid"]["pressure"] = {1};
                               j["grid"]["frequency"] = {0.1};
                               j["grid"]["amplitude"] = {1};
                           }, "fixed.json").string()}, dir);
    REQUIRE(fixed.status == 0);
    CHECK(fixed.err.find("vibroshear: note:") == std::string::npos);
    // the sweep says it too, before it runs
    const auto jobs = vibroshear::expand_grid(vibroshear::load_config(config("auto.json", nullptr)));
    CHECK(vibroshear::sweep_start_text(static_cast<int>(jobs.size()), jobs, 1)
              .find("vibroshear: note: 1 state point lies at 0.15 <= Gamma <= 4.5") != std::string::npos);
}

TEST_CASE("check and sweep: each kicked point's kick, and a warning where the transient is whole periods (no kick)") {
    const fs::path dir = scratch("check_kicked");
    const auto kicked = [&dir](double transient, const char* name) {
        return write_config(dir, [transient](nlohmann::json& j) {
            j["run"]["start"] = "kicked";
            j["run"]["transient"] = transient;
            j["grid"]["pressure"] = {1};
            j["grid"]["frequency"] = {0.5};
            j["grid"]["amplitude"] = {1};
        }, name);
    };
    // 2.3 d/V at f = 0.5 is 1.15 periods: the plane's velocity jumps from pi cos(2.3 pi) to pi.
    const Run r = run({"check", kicked(2.3, "kick.json").string()}, dir);
    CAPTURE(r.err);
    REQUIRE(r.status == 0);
    CHECK(r.err.find("kicked: p=1 f=0.5 A=1: at the window's start (2.3 d/V, phase 0.15 of a period) the plane's "
                     "velocity jumps from 1.85 to 3.14 V, its mean height by 0.81 d\n") != std::string::npos);
    CHECK(r.err.find("no kick") == std::string::npos);
    // 2 d/V is one whole period: no kick, and both check and sweep warn.
    const fs::path whole = kicked(2.0, "whole.json");
    const Run w = run({"check", whole.string()}, dir);
    CAPTURE(w.err);
    CHECK(w.err.find("vibroshear: warning: kicked: p=1 f=0.5 A=1: at the window's start (2 d/V, phase 0.00 of a "
                     "period)") != std::string::npos);
    CHECK(w.err.find("the transient is whole periods, no kick") != std::string::npos);
    const Run s = run({"sweep", whole.string(), "--out", (dir / "whole.h5").string(), "--threads", "1"}, dir);
    REQUIRE(s.status == 0);
    CHECK(s.err.find("vibroshear: warning: kicked: p=1 f=0.5 A=1") != std::string::npos);
    CHECK(contents(dir / "whole.h5").at("/points/start").rfind("kicked;", 0) == 0);
}

TEST_CASE("check: the default speed is scaled to the scene (friction x 1.54), a speed given is the scene's own") {
    const fs::path dir = scratch("check_scene_cost");
    const auto core_hours = [](const std::string& err) {
        std::smatch m;
        REQUIRE(std::regex_search(err, m, std::regex(R"(estimate: [0-9.e+-]+ hours on 1 thread \(([0-9.e+-]+) core-hours\))")));
        return std::stod(m[1]);
    };
    const fs::path plain = write_config(dir, [](nlohmann::json&) {}, "plain.json");
    const fs::path rough = write_config(dir, [](nlohmann::json& j) { j["scene"]["friction"] = 0.5; }, "rough.json");
    const Run a = run({"check", plain.string(), "--threads", "1"}, dir);
    const Run b = run({"check", rough.string(), "--threads", "1"}, dir);
    CAPTURE(b.err);
    REQUIRE(a.status == 0);
    REQUIRE(b.status == 0);
    CHECK(a.err.find(" for this scene (") == std::string::npos);
    CHECK(b.err.find("at 20 ns per particle-step x 1.54 for this scene (friction)") != std::string::npos);
    CHECK(core_hours(b.err) == doctest::Approx(1.54 * core_hours(a.err)).epsilon(0.01));
    const Run given = run({"check", rough.string(), "--threads", "1", "--ns-per-particle-step", "20"}, dir);
    CHECK(given.err.find(" for this scene (") == std::string::npos);
    CHECK(core_hours(given.err) == doctest::Approx(core_hours(a.err)).epsilon(0.01));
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
