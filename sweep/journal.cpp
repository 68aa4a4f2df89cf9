#include "sweep/journal.hpp"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <fstream>
#include <sstream>
#include <stdexcept>

#include "sweep/grid.hpp"
#include "sweep/job_record.hpp"
#include "sweep/results_file.hpp"
#include "sweep/summary.hpp"

namespace fs = std::filesystem;

namespace vibroshear {

fs::path journal_folder(const fs::path& results) { return fs::path(results.string() + ".journal"); }

Journal::Journal(const fs::path& results, const SweepConfig& config)
    : results_(results), folder_(journal_folder(results)) {
    const fs::path config_file = folder_ / "config.json";
    if (!fs::exists(config_file)) {
        if (fs::exists(results_))
            throw std::runtime_error(results_.string() + " exists but has no journal (" + folder_.string() +
                                     "): it was not written by this sweep; refusing to overwrite it");
        fs::create_directories(folder_ / "jobs");
        fs::create_directories(folder_ / "checkpoints");
        write_file_atomically(config_file, config.resolved.dump(2) + "\n");
    } else {
        std::ifstream in(config_file);
        nlohmann::json before;
        try {
            before = nlohmann::json::parse(in);
        } catch (const std::exception& e) {
            throw std::runtime_error("the journal's config " + config_file.string() + " is unreadable: " + e.what());
        }
        // run.replicas may change: every replica has an identity of its own (replica 0
        // that of a job without replicas), so the records of the replicas the new config
        // keeps are reused, those it drops stay in the journal unused, and only added
        // replicas run. A journal from before replicas existed has none: 1.
        nlohmann::json same_replicas = before;
        if (same_replicas.contains("run") && same_replicas["run"].is_object()) {
            if (!same_replicas["run"].contains("replicas")) same_replicas["run"]["replicas"] = 1;
            if (config.resolved.contains("run") && config.resolved["run"].contains("replicas"))
                same_replicas["run"]["replicas"] = config.resolved["run"]["replicas"];
        }
        if (before != config.resolved && same_replicas == config.resolved) {
            for (const auto& line : describe_changes(before, config.resolved)) replicas_change_ += line;
        } else if (before != config.resolved) {
            std::ostringstream os;
            os << "refusing to resume " << results_.string() << ": the config differs from the one it was started with:";
            for (const auto& line : describe_changes(before, config.resolved)) os << "\n  " << line;
            os << "\nrun the changed config into another --out file, or restore the old config";
            throw std::runtime_error(os.str());
        }
        fs::create_directories(folder_ / "jobs");
        fs::create_directories(folder_ / "checkpoints");
    }
    lock_fd_ = ::open((folder_ / "lock").c_str(), O_RDWR | O_CREAT, 0644);
    if (lock_fd_ < 0 || ::flock(lock_fd_, LOCK_EX | LOCK_NB) != 0) {
        if (lock_fd_ >= 0) ::close(lock_fd_);
        throw std::runtime_error("another vibroshear sweep is running on " + results_.string());
    }
    if (!replicas_change_.empty()) write_file_atomically(config_file, config.resolved.dump(2) + "\n");
}

Journal::~Journal() {
    if (lock_fd_ >= 0) {
        ::flock(lock_fd_, LOCK_UN);
        ::close(lock_fd_);
    }
}

std::map<std::uint64_t, JobOutcome> Journal::finished() const {
    std::map<std::uint64_t, JobOutcome> out;
    for (const auto& entry : fs::directory_iterator(folder_ / "jobs")) {
        if (entry.path().extension() != ".h5") continue;  // skips temporary files of a killed write
        JobOutcome o = read_job_record(entry.path());
        out.emplace(o.spec.id, std::move(o));
    }
    return out;
}

void Journal::record(const JobOutcome& outcome) {
    const fs::path final_path = folder_ / "jobs" / (id_hex(outcome.spec.id) + ".h5");
    const fs::path tmp = folder_ / "jobs" / (id_hex(outcome.spec.id) + ".h5.tmp");
    write_job_record(tmp, outcome);
    {
        const int fd = ::open(tmp.c_str(), O_RDONLY);
        if (fd >= 0) { ::fsync(fd); ::close(fd); }
    }
    fs::rename(tmp, final_path);
    std::error_code ignored;
    fs::remove(folder_ / "checkpoints" / id_hex(outcome.spec.id), ignored);
}

std::optional<JobCheckpoint> Journal::checkpoint(std::uint64_t id) const {
    return read_checkpoint(folder_ / "checkpoints" / id_hex(id));
}

void Journal::save_checkpoint(const JobCheckpoint& c) {
    write_checkpoint(folder_ / "checkpoints" / id_hex(c.job_id), c);
}

SweepSummary Journal::rebuild_results(const SweepConfig& config, const std::vector<JobSpec>& jobs) const {
    const auto done = finished();
    std::vector<JobOutcome> outcomes;
    for (const JobSpec& j : jobs) {
        auto it = done.find(j.id);
        if (it != done.end()) outcomes.push_back(it->second);
    }
    const SweepSummary summary = summarise(config, outcomes);
    const fs::path tmp = results_.string() + ".tmp";
    write_results(tmp, config, summary, outcomes);
    {
        const int fd = ::open(tmp.c_str(), O_RDONLY);
        if (fd >= 0) { ::fsync(fd); ::close(fd); }
    }
    fs::rename(tmp, results_);
    return summary;
}

}  // namespace vibroshear
