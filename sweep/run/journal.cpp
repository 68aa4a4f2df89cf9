// The journal of a sweep: its config, job records, checkpoints, running marks and lock,
// and the results file rebuilt from its records (see journal.hpp).
#include "sweep/run/journal.hpp"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <mutex>
#include <tuple>
#include <unordered_set>
#include <sstream>
#include <stdexcept>

#include "sweep/io/io_error.hpp"
#include "sweep/io/job_record.hpp"
#include "sweep/io/results_file.hpp"
#include "sweep/plan/grid.hpp"
#include "sweep/plan/shards.hpp"
#include "sweep/run/job_runner.hpp"
#include "sweep/stats/summary.hpp"

namespace fs = std::filesystem;

namespace vibroshear {

fs::path journal_folder(const fs::path& results) { return fs::path(results.string() + ".journal"); }

std::optional<nlohmann::json> read_journal_config(const fs::path& folder) {
    const fs::path file = folder / "config.json";
    std::ifstream in(file);
    if (!in) {
        std::error_code ec;
        if (!fs::exists(file, ec)) return std::nullopt;
        throw std::runtime_error("the journal's config " + file.string() + " cannot be opened");
    }
    try {
        return nlohmann::json::parse(in);
    } catch (const std::exception& e) {
        throw std::runtime_error("the journal's config " + file.string() + " is unreadable: " + e.what());
    }
}

std::string describe_job(const JobSpec& j) {
    std::ostringstream os;
    os << "p=" << j.scene.pressure << " f=" << j.scene.frequency << " A=" << j.scene.amplitude;
    if (j.replica > 0) os << " replica " << j.replica;
    return os.str();
}

namespace {

// fs calls that throw filesystem_error, as IoError naming the path and the OS error.
template <class F> void io(const std::string& what, const fs::path& path, F&& f) {
    try {
        f();
    } catch (const fs::filesystem_error& e) {
        throw_io_error(what, path, e.code().value());
    }
}

// Creates and removes a file in `folder`: its writability, tried rather than assumed
// (root passes every permission check, a read-only file system or a full disk does not).
void probe_writable(const fs::path& folder, const std::string& name) {
    const fs::path probe = folder / name;
    const int fd = ::open(probe.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (fd < 0) throw_io_error("cannot create files in", folder, errno);
    ::close(fd);
    ::unlink(probe.c_str());
}

// A changed config may grow a sweep: run.replicas, run.reference_replicas and the grid's axes may change when
// every job of the old config (its replicas the new one keeps) is a job of the new one,
// identity for identity (sweep/plan/grid.hpp), so its record is reused as it is. Anything else
// alters or drops finished jobs, except output.time_series: the records keep every series,
// and the key only says whether the results file copies them (a sweep's small file, without
// its series, is made from the same records). Empty when the change is such a growth, else why not.
std::string growth_problem(nlohmann::json before, const SweepConfig& config) {
    nlohmann::json same_grid = before;
    for (const char* section : {"grid", "run"})
        if (!same_grid.contains(section) || !same_grid[section].is_object() || !config.resolved.contains(section))
            return "(only more grid points or replicas can be added to a sweep)";
    same_grid["grid"] = config.resolved["grid"];
    for (const char* key : {"replicas", "reference_replicas"})
        if (config.resolved["run"].contains(key)) same_grid["run"][key] = config.resolved["run"][key];
    if (same_grid.contains("output") && same_grid["output"].is_object() && config.resolved.contains("output") &&
        config.resolved["output"].contains("time_series"))
        same_grid["output"]["time_series"] = config.resolved["output"]["time_series"];
    if (same_grid != config.resolved)
        return "(only more grid points or replicas can be added to a sweep, or output.time_series changed: a change "
               "of any other key alters the jobs already run)";
    SweepConfig old;
    try {
        take_shard_key(before);  // a --shard's journal
        old = parse_config(before);
    } catch (const std::exception& e) {
        return std::string("(the journal's config does not parse: ") + e.what() + ")";
    }
    std::unordered_set<std::uint64_t> now;
    for (const JobSpec& j : expand_grid(config)) now.insert(j.id);
    std::vector<std::string> dropped;
    for (const JobSpec& j : expand_grid(old))
        if (j.replica < config.replicas_of(j.reference) && !now.count(j.id)) {
            dropped.push_back(describe_job(j));
        }
    if (dropped.empty()) return {};
    std::string text = "(the new grid lacks " + std::to_string(dropped.size()) + " job(s) of the old one: ";
    for (std::size_t k = 0; k < dropped.size() && k < 5; ++k) text += (k ? "; " : "") + dropped[k];
    if (dropped.size() > 5) text += "; ...";
    return text + "; a sweep can grow, not shrink)";
}

}  // namespace

void check_results_path(const fs::path& results) {
    std::error_code ec;
    if (results.empty()) throw std::invalid_argument("--out: the results file name is empty");
    if (fs::is_directory(results, ec))
        throw std::invalid_argument("--out " + results.string() + " is a directory: give the results file's name, "
                                    "e.g. " + (results / "results.h5").string());
    const fs::path parent = results.parent_path().empty() ? fs::path(".") : results.parent_path();
    if (!fs::exists(parent, ec))
        throw std::invalid_argument("--out " + results.string() + ": its folder " + parent.string() +
                                    " does not exist (create it first)");
    if (!fs::is_directory(parent, ec))
        throw std::invalid_argument("--out " + results.string() + ": " + parent.string() + " is not a folder");
    if (fs::exists(results, ec) && !fs::is_regular_file(results, ec))
        throw std::invalid_argument("--out " + results.string() + " exists and is not a regular file");
}

Journal::Journal(const fs::path& results, const SweepConfig& config)
    : results_(results), folder_(journal_folder(results)) {
    check_results_path(results_);
    const fs::path config_file = folder_ / "config.json";
    const auto no_journal = [&] {
        if (!fs::exists(config_file) && fs::exists(results_))
            throw std::runtime_error(results_.string() + " exists but has no journal (" + folder_.string() +
                                     "): it was not written by this sweep; refusing to overwrite it");
    };
    no_journal();
    io("cannot create the journal folder", folder_, [&] { fs::create_directories(folder_); });
    // The lock first: two sweeps started at once on a new --out must not both write config.json.
    lock_fd_ = ::open((folder_ / "lock").c_str(), O_RDWR | O_CREAT, 0644);
    if (lock_fd_ < 0) throw_io_error("cannot open the journal's lock", folder_ / "lock", errno);
    if (::flock(lock_fd_, LOCK_EX | LOCK_NB) != 0) {
        ::close(lock_fd_);
        lock_fd_ = -1;
        throw std::runtime_error("another vibroshear sweep is running on " + results_.string());
    }
    // Who holds it, for `vibroshear status` from another shell: "<pid> <host>".
    {
        const std::string owner = std::to_string(::getpid()) + " " + host_name() + "\n";
        if (::ftruncate(lock_fd_, 0) == 0) {
            [[maybe_unused]] const auto written = ::pwrite(lock_fd_, owner.data(), owner.size(), 0);
        }
    }
    try {
        open_locked(config, config_file);
    } catch (...) {
        ::flock(lock_fd_, LOCK_UN);
        ::close(lock_fd_);
        lock_fd_ = -1;
        throw;
    }
}

void Journal::open_locked(const SweepConfig& config, const fs::path& config_file) {
    seed_ = config.seed;
    std::optional<nlohmann::json> journal_config = read_journal_config(folder_);
    if (!journal_config) {
        if (fs::exists(results_))
            throw std::runtime_error(results_.string() + " exists but has no journal (" + folder_.string() +
                                     "): it was not written by this sweep; refusing to overwrite it");
        write_file_atomically(config_file, config.resolved.dump(2) + "\n");
    } else {
        nlohmann::json& before = *journal_config;
        // run.replicas may change: every replica has an identity of its own (replica 0
        // that of a job without replicas), so the records of the replicas the new config
        // keeps are reused, those it drops stay in the journal unused, and only added
        // replicas run. A journal from before replicas existed has none: 1.
        // Keys added to the resolved config since a journal may have been started take
        // their defaults, which is what that older version ran with.
        for (const auto& [section, key, value] : {std::tuple{"run", "replicas", nlohmann::json(1)},
                                                  std::tuple{"scene", "max_overlap", nlohmann::json(0.05)},
                                                  std::tuple{"scene", "tangential_stiffness", nlohmann::json(2.0 / 7.0)},
                                                  std::tuple{"scene", "contact_law", nlohmann::json("linear")},
                                                  std::tuple{"scene", "dispersity",
                                                             nlohmann::json{{"distribution", "uniform"}, {"width", 0.0}}}})
            if (before.contains(section) && before[section].is_object() && !before[section].contains(key))
                before[section][key] = value;
        // An auto-stiffness sweep from before the calibrated overlap model ran the impact model.
        if (before.contains("scene") && before["scene"].is_object() && before["scene"].value("stiffness", nlohmann::json()) == "auto" &&
            !before["scene"].contains("overlap_model")) {
            before["scene"]["overlap_model"] = "impact";
            before["scene"]["overlap_margin"] = 1.0;
        }
        // run.reference_replicas came later still; its default is run.replicas.
        if (before.contains("run") && before["run"].is_object() && !before["run"].contains("reference_replicas"))
            before["run"]["reference_replicas"] = before["run"]["replicas"];
        if (before != config.resolved) {
            const std::vector<std::string> changes = describe_changes(before, config.resolved);
            const std::string problem = growth_problem(before, config);
            if (!problem.empty()) {
                std::ostringstream os;
                os << "refusing to resume " << results_.string()
                   << ": the config differs from the one it was started with:";
                for (const auto& line : changes) os << "\n  " << line;
                os << "\n" << problem;
                // A journal begun under another overlap model than the config gives (a
                // config that names none gets the default, calibrated_flow) resumes as it
                // ran once the config names the journal's.
                const auto model_of = [](const nlohmann::json& j) {
                    return j.contains("scene") && j["scene"].is_object() && j["scene"].contains("overlap_model")
                               ? j["scene"]["overlap_model"].dump()
                               : std::string();
                };
                const std::string was = model_of(before), now = model_of(config.resolved);
                if (!was.empty() && !now.empty() && was != now)
                    os << "\nthe journal's jobs ran scene.overlap_model " << was << " and this config gives " << now
                       << " (a config that names no model gets the default of \"stiffness\": \"auto\", "
                          "calibrated_flow): add \"overlap_model\": "
                       << was << " to the config's scene to resume the sweep as it ran";
                os << "\nrun the changed config into another --out file, or restore the old config";
                throw std::runtime_error(os.str());
            }
            for (const auto& line : changes) growth_ += (growth_.empty() ? "" : "; ") + line;
        }
    }
    for (const char* sub : {"jobs", "checkpoints", "running"})
        io("cannot create the journal folder", folder_ / sub, [&] { fs::create_directories(folder_ / sub); });
    // Marks of jobs that a killed run had started (we hold the lock: none of them runs).
    {
        std::error_code ec;
        for (const auto& entry : fs::directory_iterator(folder_ / "running", ec)) fs::remove(entry.path(), ec);
    }
    // Temporary files of a killed run (we hold the lock: nobody else is writing them).
    for (const fs::path& dir : {folder_, folder_ / "jobs", folder_ / "checkpoints"}) {
        std::error_code ec;
        for (const auto& entry : fs::directory_iterator(dir, ec))
            if (entry.path().extension() == ".tmp") fs::remove(entry.path(), ec);
    }
    {
        std::error_code ec;
        fs::remove(results_.string() + ".tmp", ec);
    }
    // Writability now rather than after the first job: the results file's folder, the
    // records' and the checkpoints'.
    probe_writable(results_.parent_path().empty() ? fs::path(".") : results_.parent_path(),
                   results_.filename().string() + ".probe.tmp");
    probe_writable(folder_ / "jobs", "probe.tmp");
    probe_writable(folder_ / "checkpoints", "probe.tmp");
    if (!growth_.empty()) write_file_atomically(config_file, config.resolved.dump(2) + "\n");
}

Journal::~Journal() {
    if (lock_fd_ >= 0) {
        [[maybe_unused]] const int cleared = ::ftruncate(lock_fd_, 0);  // no holder any more
        ::flock(lock_fd_, LOCK_UN);
        ::close(lock_fd_);
    }
}

void Journal::set_aside(const fs::path& file, const std::string& reason) const {
    static std::mutex mutex;  // workers (checkpoints) and the writer (records) may both set files aside
    std::lock_guard lock(mutex);
    const fs::path dir = folder_ / "rejected";
    io("cannot create", dir, [&] { fs::create_directories(dir); });
    fs::path dest = dir / file.filename();
    for (int k = 1; fs::exists(dest); ++k) dest = dir / (file.filename().string() + "." + std::to_string(k));
    std::error_code ec;
    fs::rename(file, dest, ec);
    if (ec) throw_io_error("cannot move " + file.string() + " aside to", dest, ec.value());
    std::fprintf(stderr, "\nvibroshear: set aside %s: %s; moved to %s\n", file.string().c_str(), reason.c_str(),
                 dest.string().c_str());
}

std::string job_record_problem(const fs::path& file, const JobOutcome& o, std::uint64_t sweep_seed) {
    if (file.stem().string() != id_hex(o.spec.id))
        return "its file name is not the identity of the job it holds (" + id_hex(o.spec.id) + ")";
    if (job_identity(o.spec.scene, o.spec.run, sweep_seed, o.spec.replica) != o.spec.id)
        return "its parameters (scene, run, replica) do not give its identity " + id_hex(o.spec.id) +
               ": the record was altered, or is of another sweep";
    if (o.spec.scene.seed != job_seed(sweep_seed, o.spec.id)) return "its seed is not its job's";
    if (o.spec.reference != (o.spec.scene.frequency == 0.0)) return "its reference flag does not match its frequency";
    return {};
}

std::map<std::uint64_t, JobOutcome> Journal::finished() const {
    std::map<std::uint64_t, JobOutcome> out;
    std::vector<fs::path> files;
    io("cannot read the journal folder", folder_ / "jobs", [&] {
        for (const auto& entry : fs::directory_iterator(folder_ / "jobs"))
            if (entry.path().extension() == ".h5") files.push_back(entry.path());  // skips temporary files
    });
    std::sort(files.begin(), files.end());
    // A record is trusted only when it reads whole, its checksum holds (records from before
    // the checksum have none) and its parameters give its identity; any other is set aside
    // (journal/rejected/) with the reason, and its job runs again. Never fatal.
    for (const fs::path& file : files) {
        std::string problem;
        JobOutcome o;
        try {
            o = read_job_record(file);
            problem = job_record_problem(file, o, seed_);
        } catch (const std::exception& e) {
            problem = e.what();
        }
        if (problem.empty()) {
            out.emplace(o.spec.id, std::move(o));
        } else {
            set_aside(file, "job record not trusted (" + problem + "); its job runs again");
        }
    }
    return out;
}

void Journal::record(const JobOutcome& outcome) {
    write_job_record(folder_ / "jobs" / (id_hex(outcome.spec.id) + ".h5"), outcome);  // atomically
    std::error_code ignored;
    fs::remove(folder_ / "checkpoints" / id_hex(outcome.spec.id), ignored);
    fs::remove(folder_ / "running" / id_hex(outcome.spec.id), ignored);
}

void Journal::mark_running(const JobSpec& job) {
    write_file_atomically(folder_ / "running" / id_hex(job.id), describe_job(job) + "\n");
}

std::optional<JobCheckpoint> Journal::checkpoint(const JobSpec& job) const {
    const fs::path file = folder_ / "checkpoints" / id_hex(job.id);
    std::optional<JobCheckpoint> c;
    std::string problem;
    try {
        c = read_checkpoint(file);
        if (!c) return std::nullopt;
        problem = checkpoint_problem(job, *c);
    } catch (const std::exception& e) {
        problem = e.what();
    }
    if (problem.empty()) return c;
    set_aside(file, "checkpoint not used (" + problem + "); the job starts over");
    return std::nullopt;
}

std::string checkpoint_problem(const JobSpec& job, const JobCheckpoint& c) {
    if (c.job_id != job.id) return "it is the checkpoint of job " + id_hex(c.job_id) + ", not of " + id_hex(job.id);
    const std::size_t n = static_cast<std::size_t>(job.scene.particles);
    const SystemState& s = c.state;
    for (const auto* v : {&s.x, &s.y, &s.z, &s.vx, &s.vy, &s.vz, &s.fx, &s.fy, &s.fz})
        if (v->size() != n)
            return "it holds " + std::to_string(v->size()) + " spheres, the job has " + std::to_string(n);
    const JobPlan plan = plan_job(make_scene(job.scene), job.run);
    if (c.step <= 0 || c.step % plan.checkpoint_steps != 0 || c.step >= plan.max_total_steps() || s.step != c.step)
        return "its step " + std::to_string(c.step) + " is not one of the job's checkpoint steps";
    const std::int64_t samples =
        c.step > plan.transient_steps ? (c.step - plan.transient_steps) / plan.steps_per_sample : 0;
    for (const SeriesField& f : series_fields)
        if (const std::size_t got = (c.series.*f.member).size(); static_cast<std::int64_t>(got) != samples)
            return "it holds " + std::to_string(got) + " samples of " + f.name + " where its step has " +
                   std::to_string(samples);
    return {};
}

void Journal::save_checkpoint(const JobCheckpoint& c) {
    write_checkpoint(folder_ / "checkpoints" / id_hex(c.job_id), c);
}

SweepSummary Journal::rebuild_results(const SweepConfig& config, const std::vector<JobSpec>& jobs,
                                      const Provenance& provenance, JobSummaryCache* cache) const {
    const auto done = finished();
    std::vector<JobOutcome> outcomes;
    for (const JobSpec& j : jobs) {
        auto it = done.find(j.id);
        if (it != done.end()) outcomes.push_back(it->second);
    }
    const SweepSummary summary = summarise(config, outcomes, cache);
    write_results_atomically(results_, config, summary, outcomes, provenance);
    return summary;
}

}  // namespace vibroshear
