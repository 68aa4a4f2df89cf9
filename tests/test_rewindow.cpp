// `vibroshear rewindow` (sweep/run/rewindow.hpp): a sweep's results over a later, shorter window
// of each job, from its journal's samples. The whole window gives the source's numbers; a
// later window gives, bit for bit, the samples of the run with the longer transient and the
// shorter window; failures before and after the new window; the errors a user meets.
#include <doctest/doctest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>

#include "sweep/config/config.hpp"
#include "sweep/plan/grid.hpp"
#include "sweep/io/h5.hpp"
#include "sweep/io/job_record.hpp"
#include "sweep/run/job_runner.hpp"
#include "sweep/run/journal.hpp"
#include "sweep/run/rewindow.hpp"

#include "cli_helpers.hpp"

namespace fs = std::filesystem;
using namespace vibroshear;
using vibroshear::testing::check_same;
using vibroshear::testing::contents;
using vibroshear::testing::run;
using vibroshear::testing::scratch_folder;
using vibroshear::testing::write_config;

namespace {

// configs/tiny.json (f = 0.5: a period of 2 d/V) with a window of 6 d/V, and one pressure:
// 3 jobs (the f = 0 reference and A = 0.5, 1) of 150 spheres, a few seconds.
struct Source {
    fs::path dir, results;
};
Source finished_sweep(const std::string& name) {
    Source s{scratch_folder("rewindow_" + name), {}};
    const fs::path config = write_config(s.dir, [](nlohmann::json& j) {
        j["run"]["production"] = 6;
        j["grid"]["pressure"] = {1};
    });
    s.results = s.dir / "source.h5";
    const auto r = run({"sweep", config.string(), "--out", s.results.string(), "--threads", "2"}, s.dir);
    REQUIRE_MESSAGE(r.status == 0, r.err);
    return s;
}

std::vector<JobOutcome> records_of(const fs::path& results) {
    std::vector<JobOutcome> out;
    for (const auto& e : fs::directory_iterator(journal_folder(results) / "jobs")) out.push_back(read_job_record(e.path()));
    return out;
}

std::string root_string(const fs::path& file, const std::string& name) {
    return h5::File::open_read(file).string_attribute(name);
}

}  // namespace

TEST_CASE("rewindow: the whole window with no skip gives the source's numbers bit for bit") {
    const Source s = finished_sweep("whole");
    const fs::path out = s.dir / "same.h5";
    const auto r = run({"rewindow", s.results.string(), "--window", "6", "--out", out.string()}, s.dir);
    REQUIRE_MESSAGE(r.status == 0, r.err);
    CHECK(r.err.find("vibroshear rewindow: 3 of 3 jobs") != std::string::npos);
    check_same(contents(s.results), contents(out));
    CHECK(root_string(out, "derived_from").find("source.h5 (skip 0 d/V, window 6 d/V)") != std::string::npos);
    CHECK(h5::File::open_read(s.results).has_attribute("derived_from") == false);
    CHECK(!fs::exists(journal_folder(out)));
    // Valid against results_schema/ (derived_from included).
    const std::string validate = vibroshear::testing::python_module("validate") + " " + out.string() + " > " + (s.dir / "validate.txt").string() + " 2>&1";
    CHECK_MESSAGE(std::system(validate.c_str()) == 0, vibroshear::testing::slurp(s.dir / "validate.txt"));
}

TEST_CASE("rewindow: a later window is the run with the longer transient and the shorter window, bit for bit") {
    const Source s = finished_sweep("later");
    const fs::path out = s.dir / "later.h5";
    // 1.3 d/V: 26 samples of the source's window into the transient; 2 d/V: one period.
    const auto r = run({"rewindow", s.results.string(), "--skip", "1.3", "--window", "2", "--out", out.string()}, s.dir);
    REQUIRE_MESSAGE(r.status == 0, r.err);
    const nlohmann::json config = nlohmann::json::parse(root_string(out, "config"));
    CHECK(config["run"]["transient"].get<double>() == doctest::Approx(3.3));
    CHECK(config["run"]["production"].get<double>() == 2.0);

    const RewindowOptions options{1.3, 2.0};
    const SweepConfig derived = parse_config(rewindow_config(load_config(s.dir / "config.json").resolved, options));
    const std::vector<JobSpec> jobs = expand_grid(derived);
    const JobOutcome source = records_of(s.results).front();
    JobSpec spec;
    for (const JobSpec& j : jobs)
        if (describe_job(j) == describe_job(source.spec)) spec = j;
    REQUIRE(spec.id != 0);
    spec.scene.seed = source.spec.scene.seed;
    const JobOutcome cut = rewindow_outcome(source, spec, options.skip);

    // The run itself: the source's transient plus 26 whole samples, then the new window.
    const JobPlan plan = plan_job(make_scene(spec.scene), spec.run);
    REQUIRE(std::llround(1.3 / plan.sample_time) == 26);
    JobSpec longer = spec;
    longer.run.transient = static_cast<double>(source.transient_steps + 26 * plan.steps_per_sample) * plan.dt;
    const std::optional<JobOutcome> ran = run_job(longer, std::nullopt, JobHooks{});
    REQUIRE(ran.has_value());
    CHECK(cut.transient_steps == ran->transient_steps);
    CHECK(cut.steps == ran->steps);
    CHECK(cut.window == ran->window);
    CHECK(cut.max_overlap <= source.max_overlap);
    REQUIRE(cut.series.size() == ran->series.size());
    CHECK(cut.series.size() == static_cast<std::size_t>(plan.samples));
    for (const SeriesField& f : series_fields) {
        CAPTURE(f.name);
        CHECK((cut.series.*f.member) == (ran->series.*f.member));  // bit for bit
    }
    // And the file holds that job's mean of exactly those samples.
    const h5::File file = h5::File::open_read(out);
    const std::vector<double> mu = file.open_group("jobs").open_dataset("mu").read<double>();
    const std::vector<double> H = file.open_group("jobs").open_dataset("H_mean").read<double>();
    double sum_mu = 0, sum_H = 0;
    for (std::size_t k = 0; k < ran->series.size(); ++k) sum_mu += ran->series.mu[k], sum_H += ran->series.H[k];
    const double n = static_cast<double>(ran->series.size());
    bool found = false;
    for (std::size_t k = 0; k < mu.size(); ++k)
        found = found || (std::abs(mu[k] - sum_mu / n) < 1e-12 && std::abs(H[k] - sum_H / n) < 1e-12);
    CHECK(found);
}

TEST_CASE("rewindow: a job that failed after the new window finished in the shorter run, one that failed within it stays failed") {
    JobSpec spec;
    spec.scene.particles = 150;
    spec.scene.wall_nx = 6;
    spec.scene.wall_ny = 6;
    spec.scene.stiffness = 1e3;
    spec.scene.frequency = 0.5;
    spec.scene.amplitude = 1;
    spec.run.transient = 2;
    spec.run.production = 2;
    const JobPlan plan = plan_job(make_scene(spec.scene), spec.run);
    JobOutcome source;
    source.spec = spec;
    source.dt = plan.dt;
    source.transient_steps = plan.transient_steps;
    const std::size_t samples = static_cast<std::size_t>(3 * plan.samples);
    for (std::size_t k = 0; k < samples; ++k) {
        source.series.t.push_back(static_cast<double>(static_cast<std::int64_t>(k + 1) * plan.steps_per_sample) * plan.dt);
        for (auto m : {&TimeSeries::H, &TimeSeries::mu, &TimeSeries::Fz_top, &TimeSeries::Fz_bottom, &TimeSeries::power})
            (source.series.*m).push_back(static_cast<double>(k));
        source.series.max_overlap.push_back(0.001 * static_cast<double>(k));
    }
    source.failed = true;
    source.failure = "overlap 0.31 d > 0.3 d";
    source.max_overlap = 0.31;
    source.steps = source.transient_steps + static_cast<std::int64_t>(samples) * plan.steps_per_sample;
    source.wall_time = 10;

    SUBCASE("after: finished, its overlap that of its own samples") {
        source.failure_time = static_cast<double>(source.steps) * plan.dt;  // at the end of the third window
        const JobOutcome o = rewindow_outcome(source, spec, 2.0);  // the second window
        CHECK(!o.failed);
        CHECK(o.failure.empty());
        CHECK(o.production_stop == "window");
        REQUIRE(o.series.size() == static_cast<std::size_t>(plan.samples));
        CHECK(o.series.mu.front() == static_cast<double>(plan.samples));
        CHECK(o.series.t.front() == source.series.t.front());
        CHECK(o.max_overlap == source.series.max_overlap[static_cast<std::size_t>(2 * plan.samples - 1)]);
        CHECK(o.steps == source.transient_steps + 2 * plan.samples * plan.steps_per_sample);
        CHECK(o.wall_time == doctest::Approx(10.0 * static_cast<double>(o.steps) / static_cast<double>(source.steps)));
    }
    SUBCASE("within: failed, as it was") {
        source.failure_time = static_cast<double>(source.transient_steps + plan.samples * plan.steps_per_sample + 5) * plan.dt;
        source.series = {};  // a failed run keeps what it sampled before the failure: here nothing
        const JobOutcome o = rewindow_outcome(source, spec, 0.5);
        CHECK(o.failed);
        CHECK(o.failure == source.failure);
        CHECK(o.max_overlap == 0.31);
        CHECK(o.series.size() == 0);
    }
}

TEST_CASE("rewindow: what a user can get wrong, each said once, nothing written") {
    const Source s = finished_sweep("errors");
    const fs::path out = s.dir / "out.h5";
    const auto fails = [&](const std::vector<std::string>& args, const std::string& message) {
        const auto r = run(args, s.dir);
        CAPTURE(r.err);
        CHECK(r.status == 1);
        CHECK(r.err.find(message) != std::string::npos);
        CHECK(!fs::exists(out));
    };
    // Longer than the source's window: says the job and what it has.
    fails({"rewindow", s.results.string(), "--skip", "3", "--window", "4", "--out", out.string()},
          "p=1 f=0 A=0 has 120 samples (5.98116 d/V of window): --skip and --window need 140 (6.97802 d/V)");
    fails({"rewindow", s.results.string(), "--skip", "-1", "--window", "4", "--out", out.string()}, "must be >= 0");
    fails({"rewindow", s.results.string(), "--window", "0", "--out", out.string()}, "must be > 0");
    fails({"rewindow", s.results.string(), "--out", out.string()}, "--window is required");
    // The output exists: never overwritten (the source itself, another file).
    fails({"rewindow", s.results.string(), "--window", "2", "--out", s.results.string()}, "is the source itself");
    std::ofstream(s.dir / "taken.h5") << "x";
    const auto r = run({"rewindow", s.results.string(), "--window", "2", "--out", (s.dir / "taken.h5").string()}, s.dir);
    CHECK(r.status == 1);
    CHECK(r.err.find("exists: remove it or give another --out") != std::string::npos);
    // A results file without its journal.
    fs::copy_file(s.results, s.dir / "alone.h5");
    fails({"rewindow", (s.dir / "alone.h5").string(), "--window", "2", "--out", out.string()}, "has no journal");
    // A sweep whose windows are an axis.
    nlohmann::json axis = load_config(s.dir / "config.json").resolved;
    axis["run"]["production"] = nlohmann::json::array({2, 6});
    CHECK_THROWS_WITH_AS(rewindow_config(axis, RewindowOptions{0, 2}),
                         doctest::Contains("run.production is a setting axis"), std::invalid_argument);
}
