// The progress of a sweep, on stderr: jobs done / running / left, elapsed time and an ETA
// from a cost model (steps x particles). On a terminal a live line redrawn in place (\r);
// elsewhere (a batch log, a pipe, a file) line mode: one line per finished job, its point,
// replica, mu, status and time, and the summary line after at most a minute, then every
// `interval` seconds, and at the end, each ending in \n, never a \r. --progress always: the display even off a terminal
// (in line mode there); never: nothing.
#pragma once

#include <atomic>
#include <chrono>
#include <cstdint>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

namespace vibroshear {

enum class ProgressMode { automatic, always, never };

class Progress {
public:
    // `costs`: the cost of every pending job; `slots`: threads that run jobs.
    Progress(int total_jobs, int already_done, double pending_cost, int slots, ProgressMode mode,
             double interval = 300.0);
    ~Progress();  // stops the display

    void started(int slot, double cost);
    // Done fraction of the job in this slot's estimated cost; above 1 when the job runs
    // longer than estimated (adaptive production): the excess is added to the total.
    void advanced(int slot, double fraction);
    // `what`: the job's line in line mode ("p=1 f=0.5 A=1 r0: mu 0.0523, ok, 1.2 s").
    void finished(int slot, bool failed, const std::string& what = {});
    // The slot's job stopped at a checkpoint (the sweep is interrupted): not done, its
    // cost stays in what is left.
    void stopped(int slot);

    // One line, as displayed (also used by tests).
    std::string line() const;
    // The cost of this run's jobs as estimated now: the pending jobs' costs plus what the
    // jobs run so far cost beyond their estimates (adaptive production).
    double estimated_cost() const;

private:
    void loop();
    std::string stamped(const std::string& text) const;  // "vibroshear [elapsed] text"
    double estimate_locked() const;  // estimated_cost with mutex_ held

    const int total_, done_before_, slots_;
    const double pending_cost_;
    const bool live_;    // the redrawn line (a terminal)
    const bool lines_;   // line mode (not a terminal)
    const double interval_;
    std::chrono::steady_clock::time_point start_;
    mutable std::mutex mutex_;
    int done_ = 0, failed_ = 0;
    double cost_done_ = 0;
    double cost_grown_ = 0;  // what finished jobs cost beyond their estimates
    std::vector<double> slot_cost_, slot_fraction_;
    std::atomic<bool> stop_{false};
    std::thread thread_;
};

// Seconds from the start to the first summary line in line mode: within a minute (a
// sweep's first jobs may take far longer than that), or `interval` when shorter.
double first_summary_delay(double interval);

// "1:02:03" / "12:05"
std::string format_duration(double seconds);

}  // namespace vibroshear
