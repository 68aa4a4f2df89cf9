// A finished sweep's results over a later, shorter window of each job (see rewindow.hpp).
#include "sweep/run/rewindow.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>
#include <sstream>
#include <stdexcept>

#include "engine/scene.hpp"
#include "sweep/config/config.hpp"
#include "sweep/io/job_record.hpp"
#include "sweep/io/results_file.hpp"
#include "sweep/plan/grid.hpp"
#include "sweep/run/job_runner.hpp"
#include "sweep/run/journal.hpp"
#include "sweep/stats/summary.hpp"

namespace fs = std::filesystem;

namespace vibroshear {

nlohmann::json rewindow_config(const nlohmann::json& source, const RewindowOptions& options) {
    if (!std::isfinite(options.skip) || options.skip < 0)
        throw std::invalid_argument("rewindow: --skip " + format_g6(options.skip) + " must be >= 0 (d/V)");
    if (!std::isfinite(options.window) || !(options.window > 0))
        throw std::invalid_argument("rewindow: --window " + format_g6(options.window) + " must be > 0 (d/V)");
    nlohmann::json j = source;
    nlohmann::json& run = j["run"];
    if (!run.contains("transient") || !run["transient"].is_number() || !run.contains("production"))
        throw std::invalid_argument("rewindow: the source's config has no run.transient or run.production");
    if (!run["production"].is_number())
        throw std::invalid_argument("rewindow: run.production is a setting axis of the source's sweep (" +
                                    run["production"].dump() +
                                    "): one window for all of them would join its combinations into one");
    run["transient"] = run["transient"].get<double>() + options.skip;
    run["production"] = options.window;
    run.erase("target_error");
    run.erase("max_production");
    if (j.contains("output")) {
        j["output"].erase("energy");
        j["output"]["snapshots"] = nlohmann::json::array();
    }
    return j;
}

JobOutcome rewindow_outcome(const JobOutcome& source, const JobSpec& spec, double skip) {
    const JobPlan plan = plan_job(make_scene(spec.scene), spec.run);
    if (plan.dt != source.dt)
        throw std::invalid_argument("rewindow: the record of " + describe_job(source.spec) + " ran dt = " +
                                    format_g6(source.dt) + " d/V, its scene gives " + format_g6(plan.dt) +
                                    ": it is not a record of this sweep's job");
    const std::int64_t sps = plan.steps_per_sample;
    const std::int64_t skipped = std::llround(skip / plan.sample_time);  // samples of the source's window
    const std::int64_t n = plan.samples;
    const std::int64_t transient_steps = source.transient_steps + skipped * sps;
    const std::int64_t total_steps = transient_steps + n * sps;
    const double end_time = static_cast<double>(total_steps) * plan.dt;

    JobOutcome out;
    out.spec = spec;
    out.dt = source.dt;
    out.transient_steps = transient_steps;
    out.window = plan.window;
    // A failure after the new window's end is beyond the shorter run: it finished.
    const bool failed = source.failed && !(source.failure_time > end_time);
    const std::int64_t have = static_cast<std::int64_t>(source.series.size());
    if (!failed && have < skipped + n)
        throw std::invalid_argument("rewindow: " + describe_job(source.spec) + " has " + std::to_string(have) +
                                    " samples (" + format_g6(static_cast<double>(have) * plan.sample_time) +
                                    " d/V of window): --skip and --window need " + std::to_string(skipped + n) +
                                    " (" + format_g6(static_cast<double>(skipped + n) * plan.sample_time) + " d/V)");
    const std::int64_t from = std::min(have, skipped), to = std::min(have, skipped + n);
    for (const SeriesField& f : series_fields) {
        const std::vector<double>& in = source.series.*f.member;
        (out.series.*f.member).assign(in.begin() + from, in.begin() + to);
    }
    // The times as the shorter run computes them: its production time at each sample's end.
    for (std::int64_t k = 0; k < to - from; ++k)
        out.series.t[static_cast<std::size_t>(k)] = static_cast<double>((k + 1) * sps) * plan.dt;

    if (failed) {
        out.failed = true;
        out.failure = source.failure;
        out.failure_time = source.failure_time;
        out.steps = source.steps;
        out.wall_time = source.wall_time;
        out.max_overlap = source.max_overlap;
    } else {
        out.production_stop = "window";
        out.steps = total_steps;
        out.wall_time = source.steps > 0 ? source.wall_time * static_cast<double>(total_steps) /
                                               static_cast<double>(source.steps)
                                         : 0.0;
        if (source.failed) {
            out.max_overlap = 0.0;
            for (const double x : out.series.max_overlap) out.max_overlap = std::max(out.max_overlap, x);
        } else {
            out.max_overlap = source.max_overlap;
        }
    }
    return out;
}

std::string RewindowReport::summary_line() const {
    std::ostringstream os;
    os << "vibroshear rewindow: " << rewindowed << " of " << jobs << " jobs";
    if (failed > 0) os << ", " << failed << " failed";
    if (now_finished > 0) os << ", " << now_finished << " that failed after the new window now finished";
    if (missing > 0) os << "; " << missing << " not finished in the source (not in the file)";
    return os.str();
}

RewindowReport rewindow(const fs::path& source, const fs::path& out, const RewindowOptions& options,
                        const Provenance& provenance) {
    std::error_code ec;
    if (fs::exists(out, ec) && fs::equivalent(source, out, ec))
        throw std::invalid_argument("rewindow: " + out.string() + " is the source itself");
    if (fs::exists(out, ec))
        throw std::invalid_argument("rewindow: " + out.string() +
                                    " exists: remove it or give another --out (a results file is never overwritten)");
    if (fs::exists(journal_folder(out), ec))
        throw std::invalid_argument("rewindow: " + journal_folder(out).string() +
                                    " exists (a sweep's journal): give another --out");
    check_results_path(out);
    const fs::path folder = journal_folder(source);
    const std::optional<nlohmann::json> source_json = read_journal_config(folder);
    if (!source_json)
        throw std::runtime_error("rewindow: " + source.string() + " has no journal (" +
                                 (folder / "config.json").string() +
                                 " is missing): the samples are in the journal a sweep keeps next to its file");
    const SweepConfig from = parse_config(*source_json);
    if (from.adaptive())
        throw std::invalid_argument("rewindow: " + source.string() +
                                    " is an adaptive sweep (run.replicas {\"min\", \"max\"} or grid.refine): its jobs "
                                    "were planned from the results of the window it ran, which a shorter window would "
                                    "change; run a sweep of the shorter window instead");
    const SweepConfig to = parse_config(rewindow_config(from.resolved, options));
    const std::vector<JobSpec> from_jobs = expand_grid(from), to_jobs = expand_grid(to);
    if (from_jobs.size() != to_jobs.size())
        throw std::logic_error("rewindow: the derived config has another grid than the source's");

    std::map<std::uint64_t, JobOutcome> records;
    for (const auto& entry : fs::directory_iterator(folder / "jobs", ec)) {
        if (entry.path().extension() != ".h5") continue;
        JobOutcome o = read_job_record(entry.path());
        if (const std::string problem = job_record_problem(entry.path(), o, from.seed); !problem.empty())
            throw std::runtime_error("rewindow: " + entry.path().string() + " is not a record of this sweep: " + problem);
        records.emplace(o.spec.id, std::move(o));
    }

    RewindowReport report;
    report.jobs = static_cast<int>(from_jobs.size());
    std::vector<JobOutcome> outcomes;
    for (std::size_t k = 0; k < from_jobs.size(); ++k) {
        const auto it = records.find(from_jobs[k].id);
        if (it == records.end()) {
            ++report.missing;
            continue;
        }
        JobSpec spec = to_jobs[k];
        if (describe_job(spec) != describe_job(from_jobs[k]))
            throw std::logic_error("rewindow: the derived grid's job " + describe_job(spec) + " is not " +
                                   describe_job(from_jobs[k]));
        spec.scene.seed = it->second.spec.scene.seed;  // the trajectory's
        outcomes.push_back(rewindow_outcome(it->second, spec, options.skip));
        report.failed += outcomes.back().failed ? 1 : 0;
        report.now_finished += (it->second.failed && !outcomes.back().failed) ? 1 : 0;
    }
    report.rewindowed = static_cast<int>(outcomes.size());

    Provenance derived = provenance;
    derived.derived_from = fs::absolute(source).lexically_normal().string() + " (skip " + format_g6(options.skip) +
                           " d/V, window " + format_g6(options.window) + " d/V)";
    const SweepSummary summary = summarise(to, outcomes);
    write_results_atomically(out, to, summary, outcomes, derived);
    return report;
}

}  // namespace vibroshear
