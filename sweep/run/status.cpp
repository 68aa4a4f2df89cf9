// `vibroshear status`: what a sweep has done, read from its journal alone (see status.hpp).
#include "sweep/run/status.hpp"

#include "sweep/plan/adaptive.hpp"

#include <signal.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <stdexcept>

#include <nlohmann/json.hpp>

#include "sweep/config/config.hpp"
#include "sweep/io/job_record.hpp"
#include "sweep/io/provenance.hpp"
#include "sweep/plan/grid.hpp"
#include "sweep/plan/shards.hpp"
#include "sweep/run/checkpoint.hpp"
#include "sweep/run/job_runner.hpp"
#include "sweep/run/journal.hpp"

namespace fs = std::filesystem;

namespace vibroshear {

namespace {

const char* state_name(JobState s) {
    switch (s) {
    case JobState::finished: return "finished";
    case JobState::failed: return "failed";
    case JobState::running: return "running";
    case JobState::interrupted: return "interrupted";
    case JobState::left: return "left";
    }
    return "?";
}

// The lock's holder, "<pid> <host>" (sweep/run/journal.hpp); alive when that process exists
// on this host. A holder on another host (a shared file system) is taken to be alive.
bool holder_alive(const fs::path& lock, std::string& holder) {
    std::ifstream in(lock);
    long pid = 0;
    std::string host;
    if (!(in >> pid >> host) || pid <= 0) return false;
    holder = "pid " + std::to_string(pid) + " on " + host;
    if (host != host_name()) return true;
    return ::kill(static_cast<pid_t>(pid), 0) == 0 || errno == EPERM;
}

}  // namespace

SweepStatus sweep_status(const fs::path& given) {
    SweepStatus st;
    st.results = given;
    if (given.extension() == ".journal") st.results = fs::path(given.string().substr(0, given.string().size() - 8));
    const fs::path folder = journal_folder(st.results);
    std::optional<nlohmann::json> read = read_journal_config(folder);
    if (!read)
        throw std::runtime_error(st.results.string() + ": no journal (" + (folder / "config.json").string() +
                                 " does not exist): no sweep was started with --out " + st.results.string());
    nlohmann::json resolved = std::move(*read);
    const std::string shard = take_shard_key(resolved);
    const SweepConfig config = parse_config(resolved);

    std::map<std::uint64_t, JobOutcome> records;
    std::set<std::string> marked, checkpoints;
    std::error_code ec;
    for (const auto& e : fs::directory_iterator(folder / "jobs", ec)) {
        if (e.path().extension() != ".h5") continue;  // temporary files
        try {
            JobOutcome o = read_job_record(e.path());
            records.emplace(o.spec.id, std::move(o));
        } catch (const std::exception&) {  // damaged: the sweep sets it aside and runs the job again
        }
    }
    // The jobs planned so far (with adaptive replicas or refinement, from the records).
    const SweepPlan planned = plan_sweep(config, records);
    std::vector<JobSpec> jobs = planned.jobs;
    st.adaptive = config.adaptive();
    st.rounds = planned.rounds;
    st.complete = planned.complete;
    if (!shard.empty()) {
        // A shard owns whole planning groups (sweep/plan/shards.hpp), so its own plan is
        // complete when every job planned for it has a record: plan_sweep has already added
        // whatever its finished records ask for. planned.complete speaks of the whole grid,
        // whose other shards' records are not in this journal.
        jobs = shard_jobs(config, jobs, parse_shard(shard));
        st.complete = std::all_of(jobs.begin(), jobs.end(),
                                  [&](const JobSpec& j) { return records.count(j.id) > 0; });
    }
    for (const auto& e : fs::directory_iterator(folder / "running", ec)) marked.insert(e.path().filename().string());
    for (const auto& e : fs::directory_iterator(folder / "checkpoints", ec))
        if (e.path().extension() != ".tmp") checkpoints.insert(e.path().filename().string());
    st.sweep_running = holder_alive(folder / "lock", st.holder);

    for (const JobSpec& j : jobs) {
        JobStatusLine line{j, JobState::left, {}};
        const std::string hex = id_hex(j.id);
        if (auto r = records.find(j.id); r != records.end()) {
            line.state = r->second.failed ? JobState::failed : JobState::finished;
            if (r->second.failed) line.detail = r->second.failure;
        } else if (marked.count(hex) || checkpoints.count(hex)) {
            line.state = st.sweep_running && marked.count(hex) ? JobState::running : JobState::interrupted;
            line.detail = "started, no checkpoint yet";
            if (checkpoints.count(hex)) {
                try {
                    if (const auto c = read_checkpoint(folder / "checkpoints" / hex)) {
                        const JobPlan plan = plan_job(make_scene(j.scene), j.run);
                        char buf[160];
                        std::snprintf(buf, sizeof buf, "checkpoint at %.0f %% (step %lld of %lld)",
                                      100.0 * static_cast<double>(c->step) / static_cast<double>(plan.total_steps()),
                                      static_cast<long long>(c->step), static_cast<long long>(plan.total_steps()));
                        line.detail = buf;
                    }
                } catch (const std::exception&) {
                    line.detail = "its checkpoint does not read (being replaced, or damaged)";
                }
            }
        }
        switch (line.state) {
        case JobState::finished: ++st.finished; break;
        case JobState::failed: ++st.failed; break;
        case JobState::running: ++st.running; break;
        case JobState::interrupted: ++st.interrupted; break;
        case JobState::left: ++st.left; break;
        }
        st.lines.push_back(std::move(line));
    }
    st.jobs = static_cast<int>(jobs.size());
    return st;
}

std::string SweepStatus::text() const {
    std::ostringstream os;
    os << results.string() << ": " << jobs << (jobs == 1 ? " job: " : " jobs: ") << finished << " finished, " << failed
       << " failed, " << running << " running, " << interrupted << " interrupted, " << left << " left\n";
    if (adaptive) {
        os << "adaptive: the jobs of the grid's round";
        if (rounds > 0) os << " and of " << rounds << (rounds == 1 ? " round" : " rounds") << " planned after it";
        os << (complete ? "; no round adds more: the plan is complete\n"
                        : "; more rounds may follow as jobs finish (a round is planned from finished results)\n");
    }
    if (sweep_running) os << "a sweep is running on it (" << holder << ")\n";
    else os << "no sweep is running on it" << (finished + failed < jobs ? ": the same sweep command resumes it" : "")
            << "\n";
    for (const JobStatusLine& l : lines) {
        if (l.state == JobState::finished || l.state == JobState::left) continue;
        char head[16];
        std::snprintf(head, sizeof head, "  %-12s", state_name(l.state));
        os << head << describe_job(l.job) << ": " << l.detail << "\n";
    }
    return os.str();
}

}  // namespace vibroshear
