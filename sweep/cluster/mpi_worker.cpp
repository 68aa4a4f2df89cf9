// A worker rank of an MPI run (see mpi_worker.hpp and docs/cluster.md).
#include "sweep/cluster/mpi_worker.hpp"

#include <unistd.h>

#include <atomic>
#include <condition_variable>
#include <csignal>
#include <cstring>
#include <deque>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>

#include "sweep/cluster/mpi_wire.hpp"
#include "sweep/io/io_error.hpp"
#include "sweep/plan/grid.hpp"
#include "sweep/run/checkpoint.hpp"
#include "sweep/run/job_runner.hpp"
#include "sweep/run/journal.hpp"
#include "sweep/run/snapshot.hpp"

namespace fs = std::filesystem;

namespace vibroshear::mpi {

namespace {

std::atomic<bool> worker_stop{false};    // stop running jobs at their next checkpoints
std::atomic<bool> worker_abandon{false};  // abandon them at once
std::atomic<int> worker_signals{0};

// The first signal stops the running jobs at their next checkpoints, the second abandons
// them, the third leaves at once.
extern "C" void on_worker_signal(int) {
    const int n = ++worker_signals;
    worker_stop = true;
    if (n == 2) worker_abandon = true;
    if (n >= 3) ::_exit(3);
}

// Thrown from a job's progress hook to abandon it at once.
struct Abandon {};

}  // namespace

bool run_worker(const SweepConfig& config, const fs::path& out, int threads) {
    std::signal(SIGINT, on_worker_signal);
    std::signal(SIGTERM, on_worker_signal);
    std::map<std::uint64_t, JobSpec> jobs;
    for (const JobSpec& j : expand_grid(config)) jobs.emplace(j.id, j);
    const std::map<std::uint64_t, JobSpec> grid_jobs = jobs;
    const fs::path checkpoints = journal_folder(out) / "checkpoints";

    struct Slot {
        std::uint64_t id = 0;
        bool busy = false;
        std::atomic<bool> stop{false}, abandon{false};
        std::atomic<std::int64_t> step{0}, total{0};
        std::int64_t sent_step = -1;
    };
    std::vector<std::unique_ptr<Slot>> slots;
    for (int k = 0; k < threads; ++k) slots.push_back(std::make_unique<Slot>());
    std::mutex mutex;
    std::condition_variable wake;
    std::deque<std::uint64_t> queue;
    std::deque<std::pair<int, Bytes>> replies;
    bool quitting = false, lost_ranks = false;

    const auto work = [&](std::size_t k) {
        Slot& slot = *slots[k];
        for (;;) {
            std::uint64_t id = 0;
            bool known = false;
            JobSpec job_copy;
            {
                std::unique_lock lock(mutex);
                wake.wait(lock, [&] { return quitting || !queue.empty(); });
                if (queue.empty()) return;
                id = queue.front();
                queue.pop_front();
                // Under the lock: the receiving loop adds the jobs of later rounds to `jobs`.
                const auto found = jobs.find(id);
                known = found != jobs.end();
                if (known) job_copy = found->second;
                slot.id = id;
                slot.busy = true;
                slot.stop = worker_stop.load();
                slot.abandon = worker_abandon.load();
                slot.step = 0;
                slot.sent_step = -1;
            }
            Bytes reply;
            put(reply, id);
            int tag = tag_result;
            try {
                if (!known) throw std::runtime_error("MPI: job " + id_hex(id) + " is not in this rank's plan");
                const JobSpec& job = job_copy;
                const fs::path file = checkpoints / id_hex(id);
                std::optional<JobCheckpoint> resume;
                try {
                    resume = read_checkpoint(file);
                    if (resume && resume->job_id != id) resume.reset();
                } catch (const std::exception&) {  // rank 0 set damaged ones aside: a torn one starts over
                    resume.reset();
                }
                JobHooks hooks;
                hooks.checkpoint = [&](const JobCheckpoint& c) { write_checkpoint(checkpoints / id_hex(c.job_id), c); };
                hooks.progress = [&slot](std::int64_t step, std::int64_t total) {
                    slot.step = step;
                    slot.total = total;
                    if (slot.abandon || worker_abandon) throw Abandon{};
                };
                hooks.snapshot_times = config.output.snapshot_times;
                hooks.energy = config.output.energy;
                hooks.snapshot = [&](const System& system, double requested, double t) {
                    write_snapshot(snapshot_path(out, job, config.settings.any()), system, job, requested, t);
                };
                hooks.stop = &slot.stop;
                std::optional<JobOutcome> o = run_job(job, resume, hooks);
                if (o) {
                    const Bytes record = outcome_bytes(*o);
                    reply.insert(reply.end(), record.begin(), record.end());
                } else {
                    tag = tag_stopped;
                }
            } catch (const Abandon&) {
                tag = tag_stopped;
            } catch (const IoError& e) {
                tag = tag_io_failed;
                reply.insert(reply.end(), e.what(), e.what() + std::strlen(e.what()));
            } catch (const std::exception& e) {
                tag = tag_failed;
                reply.insert(reply.end(), e.what(), e.what() + std::strlen(e.what()));
            }
            std::lock_guard lock(mutex);
            replies.emplace_back(tag, std::move(reply));
            slot.busy = false;
        }
    };
    std::vector<std::thread> pool;
    for (std::size_t k = 0; k < slots.size(); ++k) pool.emplace_back(work, k);

    auto last_beat = Clock::now() - heartbeat_every, last_progress = Clock::now();
    try {
        for (bool running = true; running;) {
            bool busy = false;
            while (auto m = poll(0)) {
                busy = true;
                const int tag = m->first.MPI_TAG;
                if (tag == tag_quit) {
                    lost_ranks = !m->second.empty() && m->second[0] != 0;
                    running = false;
                    break;
                }
                std::size_t pos = 0;
                const auto id = get<std::uint64_t>(m->second, pos);
                std::lock_guard lock(mutex);
                if (tag == tag_job) {
                    if (!jobs.count(id)) {  // planned after the grid: made from a grid job of its group
                        const auto p = get<double>(m->second, pos), f = get<double>(m->second, pos),
                                   a = get<double>(m->second, pos);
                        const auto replica = static_cast<int>(get<std::int64_t>(m->second, pos));
                        for (const auto& [grid_id, like] : grid_jobs) {
                            if (like.reference || like.scene.pressure != p) continue;
                            JobSpec j = like;
                            j.scene.frequency = f;
                            j.scene.amplitude = a;
                            j.replica = replica;
                            j.id = job_identity(j.scene, j.run, config.seed, replica);
                            if (j.id != id) continue;
                            j.scene.seed = job_seed(config.seed, j.id);
                            jobs.emplace(id, j);
                            break;
                        }
                    }
                    queue.push_back(id);
                    wake.notify_one();
                } else {
                    for (auto& s : slots)
                        if (s->busy && s->id == id) (tag == tag_stop_now ? s->abandon : s->stop) = true;
                }
            }
            std::deque<std::pair<int, Bytes>> out_now;
            {
                std::lock_guard lock(mutex);
                out_now.swap(replies);
                if (worker_stop)  // a signal: every running job stops at its next checkpoint
                    for (auto& s : slots) s->stop = true;
            }
            for (const auto& [tag, bytes] : out_now) send(0, tag, bytes), busy = true;
            const auto now = Clock::now();
            if (now - last_progress >= progress_every) {
                last_progress = now;
                std::lock_guard lock(mutex);
                for (auto& s : slots)
                    if (s->busy && s->step.load() != s->sent_step) {
                        s->sent_step = s->step.load();
                        Bytes b;
                        put(b, s->id);
                        put(b, s->sent_step);
                        put(b, s->total.load());
                        send(0, tag_progress, b);
                    }
            }
            if (now - last_beat >= heartbeat_every) {
                last_beat = now;
                send(0, tag_heartbeat, {});
            }
            if (!busy) std::this_thread::sleep_for(std::chrono::milliseconds(2));
        }
    } catch (...) {
        {
            std::lock_guard lock(mutex);
            quitting = true;
            for (auto& s : slots) s->abandon = true;
        }
        wake.notify_all();
        for (auto& t : pool) t.join();
        throw;
    }
    {
        std::lock_guard lock(mutex);
        quitting = true;
        for (auto& s : slots) s->stop = true;  // (none should be running: rank 0 waited for them)
    }
    wake.notify_all();
    for (auto& t : pool) t.join();
    return lost_ranks;
}

}  // namespace vibroshear::mpi
