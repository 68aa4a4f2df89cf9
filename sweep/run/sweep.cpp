// A whole sweep: its jobs over OpenMP threads in waves, one writer thread for the journal
// and the results file (see sweep.hpp).
#include "sweep/run/sweep.hpp"

#include <omp.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdio>
#include <ctime>
#include <deque>
#include <fstream>
#include <mutex>
#include <iostream>
#include <map>
#include <numeric>
#include <sstream>
#include <thread>

#include "engine/system.hpp"
#include "sweep/io/io_error.hpp"
#include "sweep/io/results_file.hpp"
#include "sweep/plan/adaptive.hpp"
#include "sweep/plan/grid.hpp"
#include "sweep/run/job_runner.hpp"
#include "sweep/run/journal.hpp"
#include "sweep/run/preflight.hpp"
#include "sweep/run/snapshot.hpp"
#include "sweep/stats/statistics.hpp"
#include "sweep/stats/summary.hpp"

namespace fs = std::filesystem;

namespace vibroshear {

namespace {

std::atomic<bool> stop_requested{false};  // stop at the jobs' next checkpoints
std::atomic<int> stop_signals{0};          // signals received: 2 or more abandons running jobs at once

// Thrown from a job's progress hook to abandon it at once (a second Ctrl-C, or an I/O
// error elsewhere): it loses only its progress since its last checkpoint. Not a
// std::exception, so that nothing mistakes it for a job failure.
struct AbandonJob {};

// The first I/O error of the sweep (workers' checkpoints, the writer's records and results).
class FirstError {
public:
    void set(std::exception_ptr e) {
        std::lock_guard lock(mutex_);
        if (!error_) error_ = std::move(e);
        stop_requested = true;
    }
    std::exception_ptr get() {
        std::lock_guard lock(mutex_);
        return error_;
    }

private:
    std::mutex mutex_;
    std::exception_ptr error_;
};

const auto describe = describe_job;

// A finished job in the progress's line mode: "p=1 f=0.5 A=1 r0: mu 0.0523, ok, 1.2 s"
// (drifting by the sweep's drift test; failed with its reason).
std::string job_line(const JobOutcome& o, const SweepConfig& config) {
    const JobSpec& j = o.spec;
    std::ostringstream os;
    os << "p=" << j.scene.pressure << " f=" << j.scene.frequency << " A=" << j.scene.amplitude << " r" << j.replica
       << ": ";
    char buf[64];
    if (o.failed || o.series.size() == 0) {
        os << "failed (" << (o.failed ? o.failure : std::string("no samples")) << ")";
    } else {
        const TimeSeries& s = o.series;
        const bool drifting = check_drift(s.t, s.mu, config.analysis.drift_sigmas).drifting ||
                              check_drift(s.t, s.H, config.analysis.drift_sigmas).drifting;
        std::snprintf(buf, sizeof buf, "mu %.4g, ", mean(s.mu));
        os << buf << (drifting ? "drifting" : "ok");
    }
    std::snprintf(buf, sizeof buf, ", %.3g s", o.wall_time);
    os << buf;
    return os.str();
}

// The one thread that writes HDF5: job records and the rebuilt results file.
class Writer {
public:
    // `statistics`: each finished job's statistics, computed at its first rebuild and kept
    // across the sweep's waves (only this thread touches it while the writer runs).
    Writer(Journal& journal, const SweepConfig& config, const std::vector<JobSpec>& jobs, double interval,
           FirstError& io_error, JobSummaryCache& statistics, const Provenance& provenance)
        : journal_(journal), config_(config), jobs_(jobs), interval_(interval), io_error_(io_error),
          job_statistics_(statistics), provenance_(provenance), thread_([this] { loop(); }) {}
    ~Writer() {
        try {
            finish();
        } catch (...) {  // already kept in io_error_
        }
    }

    void push(JobOutcome outcome) {
        {
            std::lock_guard lock(mutex_);
            queue_.push_back(std::move(outcome));
        }
        wake_.notify_one();
    }
    // Writes what is queued, rebuilds the results file, and ends the thread. Rethrows
    // the first I/O error the writer met. summary() is then that of the final file.
    void finish() {
        {
            std::lock_guard lock(mutex_);
            if (done_) return;
            done_ = true;
        }
        wake_.notify_one();
        thread_.join();
        if (error_) std::rethrow_exception(error_);
    }

    const SweepSummary& summary() const { return summary_; }
    double cpu_seconds() const { return cpu_seconds_; }  // after finish(): the writer thread's CPU time

private:
    void loop() {
        auto last = std::chrono::steady_clock::now();
        double rebuild_seconds = 0.0;
        bool dirty = false;
        for (;;) {
            std::unique_lock lock(mutex_);
            wake_.wait_for(lock, std::chrono::seconds(1), [this] { return done_ || !queue_.empty(); });
            std::deque<JobOutcome> batch;
            batch.swap(queue_);
            const bool ending = done_;
            lock.unlock();
            // After an error nothing more is written: the outcomes not recorded keep their
            // checkpoints (a record drops its job's checkpoint only once written), so their
            // jobs continue from there when the sweep is resumed.
            if (error_) {
                if (ending) return;
                continue;
            }
            try {
                for (const JobOutcome& o : batch) journal_.record(o);
                dirty = dirty || !batch.empty();
                // While jobs run, rebuild the results file at most every `interval_`
                // seconds, and never spend more than a tenth of the time on it (a large
                // sweep's bootstraps take a while), so the workers keep their cores.
                const auto now = std::chrono::steady_clock::now();
                const double since = std::chrono::duration<double>(now - last).count();
                if (ending || (dirty && since >= std::max(interval_, 10.0 * rebuild_seconds))) {
                    summary_ = journal_.rebuild_results(config_, jobs_, provenance_, &job_statistics_);
                    last = std::chrono::steady_clock::now();
                    rebuild_seconds = std::chrono::duration<double>(last - now).count();
                    dirty = false;
                }
            } catch (...) {
                if (!error_) error_ = std::current_exception();
                io_error_.set(error_);  // the workers stop too
            }
            if (ending) {
                timespec t{};
                clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);  // this thread's CPU: records, rebuilds, bootstraps
                cpu_seconds_ = static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
                return;
            }
        }
    }

    Journal& journal_;
    const SweepConfig& config_;
    const std::vector<JobSpec>& jobs_;
    const double interval_;
    FirstError& io_error_;
    std::mutex mutex_;
    std::condition_variable wake_;
    std::deque<JobOutcome> queue_;
    bool done_ = false;
    std::exception_ptr error_;
    SweepSummary summary_;
    JobSummaryCache& job_statistics_;
    const Provenance& provenance_;
    double cpu_seconds_ = 0;
    std::thread thread_;
};

}  // namespace

int request_stop() {
    stop_requested = true;
    return ++stop_signals;
}

std::vector<PlacementProblem> check_placements(const std::vector<JobSpec>& jobs, int threads) {
    std::vector<std::string> reasons(jobs.size());
    const auto n = static_cast<std::int64_t>(jobs.size());
#pragma omp parallel for schedule(dynamic, 1) num_threads(threads > 0 ? threads : omp_get_max_threads())
    for (std::int64_t k = 0; k < n; ++k) {
        try {
            const System system(make_scene(jobs[k].scene));  // places the spheres as the job will
        } catch (const std::exception& e) {
            reasons[k] = e.what();
        }
    }
    std::vector<PlacementProblem> out;
    for (std::size_t k = 0; k < jobs.size(); ++k)
        if (!reasons[k].empty()) out.push_back({jobs[k], describe(jobs[k]) + ": " + reasons[k]});
    return out;
}

void sort_in_schedule_order(std::vector<std::size_t>& order, const std::vector<JobSpec>& jobs,
                            const std::vector<double>& cost) {
    std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
        if (jobs[a].reference != jobs[b].reference) return jobs[a].reference;
        return cost[a] > cost[b];
    });
}

std::string SweepTiming::line() const {
    const double cores = wall * threads;
    const auto pc = [&](double x) { return cores > 0 ? 100.0 * x / cores : 0.0; };
    char buf[512];
    std::snprintf(buf, sizeof buf,
                  "vibroshear: time: %.4g s x %d threads = %.4g thread-s: engine %.2f %%, checkpoints %.2f %%, "
                  "the jobs' setup and samples %.2f %%, outside the jobs (scheduling, idle threads, the final "
                  "results file) %.2f %%; the writer thread's CPU (records, results file, bootstraps) %.2f %%",
                  wall, threads, cores, pc(engine), pc(checkpoints), pc(in_jobs - engine - checkpoints),
                  pc(cores - in_jobs), pc(writer_cpu));
    return buf;
}

std::string SweepReport::summary_line() const {
    std::ostringstream os;
    os << "vibroshear: " << finished << " of " << jobs << " jobs finished";
    if (already_done > 0) os << " (" << already_done << " from an earlier run)";
    // Drifting jobs are kept, their errors widened by the trend (sweep/stats/statistics.hpp); say so,
    // lest a first sweep look broken: the trend over a window is often the layer's slow
    // fluctuations, which a longer transient does not remove (docs/model.md §4).
    if (drifting > 0)
        os << ", " << drifting
           << " not steady (flagged drifting: mu or H trends over the window by more than analysis.drift_sigmas "
              "errors of the trend, each reason in /jobs/status_reason; kept, with errors widened by the trend; often "
              "the layer's slow fluctuations rather than an unfinished transient)";
    if (failed > 0) os << ", " << failed << " failed";
    if (phase_compared > 0)
        os << "; measured phase agrees with the predicted one (the study's eqs. 2-3, docs/model.md (3.6)-(3.7)) for "
           << phase_agree << " of " << phase_compared << " vibrated points";
    if (phase_undetermined > 0) os << " (" << phase_undetermined << " more undetermined)";
    if (bistable > 0) os << "; " << bistable << (bistable == 1 ? " point" : " points") << " on two branches (bistable)";
    if (rounds > 0) os << "; " << rounds << (rounds == 1 ? " adaptive round" : " adaptive rounds");
    if (interrupted) os << "; interrupted: run the same command again to resume";
    return os.str();
}

SweepReport run_sweep(const SweepConfig& config, const fs::path& out, const SweepOptions& options) {
    stop_requested = false;
    stop_signals = 0;
    const auto select = [&options](std::vector<JobSpec> jobs) {
        return options.select_jobs ? options.select_jobs(std::move(jobs)) : jobs;
    };
    check_snapshot_times(config, select(expand_grid(config)));  // before the journal: a refused config leaves nothing
    Journal journal(out, config);
    std::map<std::uint64_t, JobOutcome> done = journal.finished();
    // Each finished job's statistics, computed once: the writer's rebuilds during a wave and
    // the planner between waves share them.
    JobSummaryCache job_statistics;
    SweepPlan plan = plan_sweep(config, done, &job_statistics);
    std::vector<JobSpec> jobs = select(plan.jobs);
    if (!journal.growth().empty()) {
        std::size_t reused = 0;
        for (const JobSpec& j : jobs) reused += done.count(j.id);
        const std::size_t to_run = jobs.size() - reused;
        std::cerr << "vibroshear: config changes that keep every finished job (" << journal.growth() << "): " << reused
                  << (reused == 1 ? " finished job reused, " : " finished jobs reused, ") << to_run
                  << (to_run == 1 ? " job to run\n" : " jobs to run\n");
    }

    SweepReport report;
    for (const JobSpec& j : jobs) report.already_done += done.count(j.id) > 0 ? 1 : 0;
    const int threads = options.threads > 0 ? options.threads : omp_get_max_threads();
    Provenance provenance = options.provenance;  // the results file's root attributes
    provenance.threads = threads;
    {  // The first lines, at once: what `vibroshear check` would say of the jobs to run (sweep/run/preflight.hpp).
        std::vector<JobSpec> to_run;
        for (const JobSpec& j : jobs)
            if (!done.count(j.id)) to_run.push_back(j);
        std::cerr << sweep_start_text(static_cast<int>(jobs.size()), to_run, threads) << std::flush;
    }
    SweepSummary final_summary;
    FirstError io_error;
    const auto sweep_start = std::chrono::steady_clock::now();
    std::vector<JobTiming> slot_timing(static_cast<std::size_t>(threads));
    std::vector<double> slot_in_jobs(static_cast<std::size_t>(threads), 0.0);
    if (!config.output.snapshot_times.empty()) {
        std::error_code ec;
        fs::create_directories(snapshot_folder(out), ec);
        if (ec) throw_io_error("cannot create the snapshot folder", snapshot_folder(out), ec.value());
    }

    // Waves: the jobs planned and not yet finished run; with adaptive replicas or
    // refinement (sweep/plan/adaptive.hpp) their outcomes may plan more, which run in the next
    // wave. A plain sweep has one wave. Every wave ends with the results file rebuilt.
    for (int wave = 0;; ++wave) {
        std::vector<std::size_t> pending;
        std::vector<double> cost(jobs.size());
        for (std::size_t k = 0; k < jobs.size(); ++k) {
            cost[k] = job_cost(jobs[k]);
            if (!done.count(jobs[k].id)) pending.push_back(k);
        }
        report.jobs = static_cast<int>(jobs.size());
        if (pending.empty() && wave > 0) break;
        if (wave > 0)
            std::cerr << "vibroshear: round " << plan.rounds << " of the adaptive plan: " << pending.size()
                      << (pending.size() == 1 ? " more job (" : " more jobs (") << jobs.size() << " planned in all)\n";
        sort_in_schedule_order(pending, jobs, cost);
        const double pending_cost = std::accumulate(pending.begin(), pending.end(), 0.0,
                                                    [&](double s, std::size_t k) { return s + cost[k]; });
        std::mutex done_mutex;
        {
            Writer writer(journal, config, jobs, options.rebuild_interval, io_error, job_statistics, provenance);
            Progress progress(report.jobs, report.jobs - static_cast<int>(pending.size()), pending_cost, threads,
                              options.progress, options.progress_interval);
            std::atomic<int> ran{0};
            const auto n_pending = static_cast<std::int64_t>(pending.size());

#pragma omp parallel for schedule(dynamic, 1) num_threads(threads)
            for (std::int64_t q = 0; q < n_pending; ++q) {
                if (stop_requested) continue;
                const JobSpec& job = jobs[pending[q]];
                const int slot = omp_get_thread_num();
                progress.started(slot, cost[pending[q]]);
                try {
                    journal.mark_running(job);
                } catch (const IoError&) {
                    io_error.set(std::current_exception());
                }
                JobOutcome outcome;
                bool stopped = false;
                const auto job_start = std::chrono::steady_clock::now();
                try {
                    // Only the job's own checkpoint: a damaged or foreign one is set aside.
                    const std::optional<JobCheckpoint> resume = journal.checkpoint(job);
                    JobHooks hooks;
                    hooks.checkpoint = [&](const JobCheckpoint& c) { journal.save_checkpoint(c); };
                    // The fraction of the job's estimated cost (its base window): beyond 1 while
                    // an adaptive job extends its window, which grows the display's estimate.
                    const double base_steps = cost[pending[q]] / static_cast<double>(job.scene.particles);
                    hooks.progress = [&progress, slot, base_steps](std::int64_t step, std::int64_t) {
                        progress.advanced(slot, static_cast<double>(step) / base_steps);
                        if (stop_signals.load() >= 2) throw AbandonJob{};
                    };
                    hooks.snapshot_times = config.output.snapshot_times;
                    hooks.energy = config.output.energy;
                    hooks.snapshot = [&](const System& system, double requested, double t) {
                        write_snapshot(snapshot_path(out, job, config.settings.any()), system, job, requested, t);
                    };
                    hooks.stop = &stop_requested;
                    hooks.timing = &slot_timing[static_cast<std::size_t>(slot)];
                    auto result = options.run_job ? options.run_job(job, resume, hooks) : run_job(job, resume, hooks);
                    if (result) outcome = std::move(*result);
                    else stopped = true;
                } catch (const AbandonJob&) {
                    stopped = true;
                } catch (const IoError&) {  // not the job's fault: the sweep stops, the job resumes later
                    io_error.set(std::current_exception());
                    stopped = true;
                } catch (const std::exception& e) {
                    outcome = {};
                    outcome.spec = job;
                    outcome.failed = true;
                    outcome.failure = e.what();
                }
                slot_in_jobs[static_cast<std::size_t>(slot)] +=
                    std::chrono::duration<double>(std::chrono::steady_clock::now() - job_start).count();
                if (stopped) progress.stopped(slot);
                else progress.finished(slot, outcome.failed, job_line(outcome, config));
                if (!stopped) {
                    ++ran;
                    {
                        std::lock_guard lock(done_mutex);
                        done[outcome.spec.id] = outcome;
                    }
                    writer.push(std::move(outcome));
                }
            }
            report.ran += ran;
            report.interrupted = stop_requested.load();
            try {
                writer.finish();
            } catch (...) {
                io_error.set(std::current_exception());
            }
            final_summary = writer.summary();
            report.timing.writer_cpu += writer.cpu_seconds();
        }
        if (report.interrupted || io_error.get()) break;
        plan = plan_sweep(config, done, &job_statistics);
        jobs = select(plan.jobs);
    }
    report.timing.threads = threads;
    report.timing.wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - sweep_start).count();
    for (int k = 0; k < threads; ++k) {
        report.timing.in_jobs += slot_in_jobs[static_cast<std::size_t>(k)];
        report.timing.engine += slot_timing[static_cast<std::size_t>(k)].engine;
        report.timing.checkpoints += slot_timing[static_cast<std::size_t>(k)].checkpoints;
    }
    if (const std::exception_ptr e = io_error.get()) std::rethrow_exception(e);

    // The counts come from the summary the final results file was written from.
    const SweepSummary& summary = final_summary;
    for (const JobSummary& s : summary.jobs) {
        if (s.status == JobStatus::failed) report.failures.push_back(describe(s.spec) + ": " + s.status_reason);
        if (s.status == JobStatus::drifting) ++report.drifting;
    }
    report.failed = summary.failed;
    report.finished = static_cast<int>(summary.jobs.size()) - summary.failed;
    report.phase_compared = summary.phase_compared;
    report.phase_agree = summary.phase_agree;
    report.phase_undetermined = summary.undetermined;
    report.bistable = summary.bistable;
    report.rounds = plan.rounds;
    if (static_cast<int>(summary.jobs.size()) < report.jobs && !report.interrupted) report.interrupted = true;
    return report;
}

}  // namespace vibroshear
