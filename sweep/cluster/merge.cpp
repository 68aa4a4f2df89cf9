// Shards joined into one results file (see merge.hpp).
#include "sweep/cluster/merge.hpp"

#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <stdexcept>

#include "sweep/config/config.hpp"
#include "sweep/io/job_record.hpp"
#include "sweep/plan/adaptive.hpp"
#include "sweep/plan/grid.hpp"
#include "sweep/plan/shards.hpp"
#include "sweep/run/journal.hpp"

namespace fs = std::filesystem;

namespace vibroshear {

namespace {

struct ShardJournal {
    fs::path results, folder;
    nlohmann::json config;  // without the shard key
    std::string shard;      // "I/N", empty for a journal of a whole sweep
};

ShardJournal open_shard(const fs::path& results) {
    ShardJournal s{results, journal_folder(results), {}, {}};
    std::optional<nlohmann::json> config = read_journal_config(s.folder);
    if (!config)
        throw std::runtime_error("merge: " + results.string() + " has no journal (" +
                                 (s.folder / "config.json").string() +
                                 " is missing): give the results files the shards wrote with --out, "
                                 "next to their .journal folders");
    s.config = std::move(*config);
    s.shard = take_shard_key(s.config);
    return s;
}

}  // namespace

std::string MergeReport::summary_line() const {
    std::ostringstream os;
    os << "vibroshear merge: " << finished << " of " << jobs << " jobs finished (" << copied
       << " records copied from the shards";
    if (already > 0) os << ", " << already << " already merged";
    os << ")";
    if (failed > 0) os << ", " << failed << " failed";
    if (!missing.empty())
        os << "; " << missing.size() << " missing: run their shards and merge again, or run "
           << "`vibroshear sweep CONFIG --out` on the merged file to run just these";
    return os.str();
}

MergeReport merge_shards(const fs::path& out, const std::vector<fs::path>& shard_files, const Provenance& provenance) {
    if (shard_files.empty()) throw std::invalid_argument("merge: give at least one shard's results file");
    std::vector<ShardJournal> shards;
    std::error_code ec;
    for (const fs::path& f : shard_files) {
        if (fs::absolute(f).lexically_normal() == fs::absolute(out).lexically_normal())
            throw std::invalid_argument("merge: " + out.string() + " is both the output and a shard");
        shards.push_back(open_shard(f));
    }
    // Every shard must be of the same sweep: the same resolved config apart from "shard".
    for (std::size_t k = 1; k < shards.size(); ++k) {
        if (shards[k].config == shards[0].config) continue;
        std::ostringstream os;
        os << "merge: " << shards[k].results.string() << " was run with another config than "
           << shards[0].results.string() << " (apart from the shard spec):";
        for (const std::string& line : describe_changes(shards[0].config, shards[k].config)) os << "\n  " << line;
        throw std::runtime_error(os.str());
    }
    std::set<std::string> specs;
    for (const ShardJournal& s : shards)
        if (!s.shard.empty() && !specs.insert(s.shard).second)
            throw std::runtime_error("merge: shard " + s.shard + " is given twice (" + s.results.string() + ")");

    const SweepConfig config = parse_config(shards[0].config);
    std::vector<JobSpec> jobs = expand_grid(config);
    if (config.adaptive()) {
        // The jobs depend on results (sweep/plan/adaptive.hpp): planned from every trustworthy
        // record of the shards, as the whole sweep plans them from its own.
        std::map<std::uint64_t, JobOutcome> found;
        for (const ShardJournal& s : shards) {
            std::error_code list_ec;
            for (const auto& entry : fs::directory_iterator(s.folder / "jobs", list_ec)) {
                if (entry.path().extension() != ".h5") continue;
                try {
                    JobOutcome o = read_job_record(entry.path());
                    if (job_record_problem(entry.path(), o, config.seed).empty()) found.emplace(o.spec.id, std::move(o));
                } catch (const std::exception&) {  // reported with the reason in the copy below
                }
            }
        }
        jobs = plan_sweep(config, found).jobs;
    }
    std::map<std::uint64_t, std::size_t> index;
    for (std::size_t k = 0; k < jobs.size(); ++k) index.emplace(jobs[k].id, k);

    MergeReport report;
    report.jobs = static_cast<int>(jobs.size());
    Journal journal(out, config);  // refuses an OUT.h5 of another sweep, or one in use
    const auto before = journal.finished();
    std::set<std::uint64_t> have;
    for (const auto& [id, o] : before)
        if (index.count(id)) have.insert(id);
    report.already = static_cast<int>(have.size());

    for (const ShardJournal& s : shards) {
        std::vector<fs::path> files;
        for (const auto& entry : fs::directory_iterator(s.folder / "jobs", ec))
            if (entry.path().extension() == ".h5") files.push_back(entry.path());
        std::sort(files.begin(), files.end());
        for (const fs::path& file : files) {
            JobOutcome o;
            std::string problem;
            try {
                o = read_job_record(file);
                problem = job_record_problem(file, o, config.seed);
                if (problem.empty() && !index.count(o.spec.id))
                    problem = config.adaptive() ? "its job is not in the sweep's plan" : "its job is not in the sweep's grid";
            } catch (const std::exception& e) {
                problem = e.what();
            }
            if (!problem.empty()) {
                report.warnings.push_back(file.string() + " left out: " + problem);
                continue;
            }
            if (!have.insert(o.spec.id).second) continue;  // in another shard too (or merged before)
            journal.record(o);
            ++report.copied;
        }
    }

    const SweepSummary summary = journal.rebuild_results(config, jobs, provenance);
    report.failed = summary.failed;
    report.finished = static_cast<int>(summary.jobs.size()) - summary.failed;
    // Which shard each missing job belongs to, when the shards agree on N.
    int count = 0;
    for (const ShardJournal& s : shards)
        if (!s.shard.empty()) {
            const int n = parse_shard(s.shard).count;
            count = (count == 0 || count == n) ? n : -1;
        }
    const std::vector<int> of = count > 0 ? shard_assignment(config, jobs, count) : std::vector<int>{};
    std::set<std::uint64_t> recorded;
    for (const JobSummary& j : summary.jobs) recorded.insert(j.spec.id);
    for (std::size_t k = 0; k < jobs.size(); ++k)
        if (!recorded.count(jobs[k].id))
            report.missing.push_back(describe_job(jobs[k]) + (count > 0 ? " (shard " + std::to_string(of[k]) + "/" +
                                                                          std::to_string(count) + ")"
                                                                    : std::string()));
    return report;
}

}  // namespace vibroshear
