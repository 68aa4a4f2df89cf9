// Adaptive sweeps: rounds of replicas and refined frequencies (sweep/plan/adaptive.hpp), the
// same file on 1 and 2 threads and after SIGKILL; adaptive production (run.target_error,
// run.max_production): where a job decides, the cap, a job resumed in an extension, and
// the same end to end through the executable.
#include <doctest/doctest.h>

#include <signal.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <system_error>
#include <thread>
#include <vector>

#include "sweep/run/checkpoint.hpp"
#include "sweep/config/config.hpp"
#include "sweep/plan/grid.hpp"
#include "sweep/io/h5.hpp"
#include "sweep/run/job_runner.hpp"

#include "cli_helpers.hpp"
#include "sweep_helpers.hpp"

namespace fs = std::filesystem;
using namespace vibroshear;

using namespace vibroshear::testing;
using namespace vibroshear::testing::sweep_tests;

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

TEST_CASE("adaptive: rounds of replicas and refined frequencies, the same file on 1 and 2 threads") {
    const fs::path dir = scratch("adaptive_threads");
    const fs::path config = write_config(dir, [](nlohmann::json& j) { make_adaptive(j); });
    const Run one = run({"sweep", config.string(), "--out", (dir / "one.h5").string(), "--threads", "1"}, dir);
    const Run two = run({"sweep", config.string(), "--out", (dir / "two.h5").string(), "--threads", "2"}, dir);
    CAPTURE(two.err);
    REQUIRE(one.status == 0);
    REQUIRE(two.status == 0);
    CHECK(two.err.find(" adaptive round") != std::string::npos);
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
    // status says the plan is adaptive and complete, with its rounds.
    const Run status = run({"status", (dir / "one.h5").string()}, dir);
    REQUIRE(status.status == 0);
    CAPTURE(status.err);
    CHECK(status.err.find("adaptive: the jobs of the grid's round and of ") != std::string::npos);
    CHECK(status.err.find("planned after it; no round adds more: the plan is complete") != std::string::npos);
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
