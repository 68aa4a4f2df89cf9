// Shards and the MPI farm (see distributed.hpp and docs/cluster.md).
#include "sweep/cluster/distributed.hpp"


#include <omp.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <csignal>
#include <cstdlib>
#include <cstring>
#include <deque>
#include <fstream>
#include <iostream>
#include <iterator>
#include <map>
#include <memory>
#include <mutex>
#include <numeric>
#include <sstream>
#include <stdexcept>
#include <thread>

#include "sweep/io/io_error.hpp"
#include "sweep/io/job_record.hpp"
#include "sweep/plan/grid.hpp"
#include "sweep/run/checkpoint.hpp"
#include "sweep/run/job_runner.hpp"
#include "sweep/run/journal.hpp"
#include "sweep/run/snapshot.hpp"

#ifdef VIBROSHEAR_HAVE_MPI
#include <mpi.h>
#endif

namespace fs = std::filesystem;

namespace vibroshear {

namespace {

bool env_set(const char* name) {
    const char* v = std::getenv(name);
    return v != nullptr && *v != '\0';
}

// The number of processes the launcher started, from its environment (1 when unknown).
[[maybe_unused]] int launched_size() {
    for (const char* name : {"OMPI_COMM_WORLD_SIZE", "PMI_SIZE", "MV2_COMM_WORLD_SIZE"})
        if (env_set(name)) return std::max(1, std::atoi(std::getenv(name)));
    return 1;
}

}  // namespace

bool mpi_launched() {
    for (const char* name : {"OMPI_COMM_WORLD_SIZE", "PMIX_RANK", "PMI_RANK", "PMI_SIZE", "MV2_COMM_WORLD_SIZE"})
        if (env_set(name)) return true;
    return false;
}

#ifdef VIBROSHEAR_HAVE_MPI
bool built_with_mpi() { return true; }
#else
bool built_with_mpi() { return false; }
#endif

#ifdef VIBROSHEAR_HAVE_MPI
namespace {

using Clock = std::chrono::steady_clock;
using Bytes = std::vector<char>;

// Messages (MPI tags). Rank 0 -> worker: job (id), stop (id: at its next checkpoint),
// stop_now (id: abandon at once), quit. Worker -> rank 0: the reply to a job (id, then
// the record's bytes, or the reason), progress (id, step, total), heartbeat.
enum Tag : int {
    tag_job = 2, tag_stop = 3, tag_stop_now = 4, tag_quit = 5,
    tag_result = 10, tag_stopped = 11, tag_failed = 12, tag_io_failed = 13, tag_progress = 14, tag_heartbeat = 15,
};

template <class T> void put(Bytes& b, const T& v) {
    const char* p = reinterpret_cast<const char*>(&v);
    b.insert(b.end(), p, p + sizeof(T));
}
template <class T> T get(const Bytes& b, std::size_t& pos) {
    if (pos + sizeof(T) > b.size()) throw std::runtime_error("MPI: a message is shorter than its format");
    T v;
    std::memcpy(&v, b.data() + pos, sizeof(T));
    pos += sizeof(T);
    return v;
}

void check(int rc, const char* what) {
    if (rc == MPI_SUCCESS) return;
    char text[MPI_MAX_ERROR_STRING];
    int len = 0;
    MPI_Error_string(rc, text, &len);
    throw std::runtime_error(std::string("MPI: ") + what + ": " + std::string(text, static_cast<std::size_t>(len)));
}

void send(int rank, int tag, const Bytes& b) {
    check(MPI_Send(b.data(), static_cast<int>(b.size()), MPI_BYTE, rank, tag, MPI_COMM_WORLD), "send");
}

// A received message, if one is waiting (from `source`, or any).
std::optional<std::pair<MPI_Status, Bytes>> poll(int source) {
    int flag = 0;
    MPI_Status status;
    check(MPI_Iprobe(source, MPI_ANY_TAG, MPI_COMM_WORLD, &flag, &status), "probe");
    if (!flag) return std::nullopt;
    int count = 0;
    MPI_Get_count(&status, MPI_BYTE, &count);
    Bytes b(static_cast<std::size_t>(count));
    check(MPI_Recv(b.data(), count, MPI_BYTE, status.MPI_SOURCE, status.MPI_TAG, MPI_COMM_WORLD, MPI_STATUS_IGNORE),
          "receive");
    return std::pair{status, std::move(b)};
}

// A JobOutcome travels as the bytes of its job record (sweep/io/job_record.cpp: every field,
// doubles bitwise, checksummed), through a file in the local temporary folder.
fs::path scratch_record(std::uint64_t id) {
    static std::atomic<int> counter{0};
    return fs::temp_directory_path() /
           ("vibroshear-" + std::to_string(::getpid()) + "-" + std::to_string(counter++) + "-" + id_hex(id) + ".h5");
}
Bytes outcome_bytes(const JobOutcome& o) {
    const fs::path file = scratch_record(o.spec.id);
    write_job_record(file, o);
    std::ifstream in(file, std::ios::binary);
    Bytes b((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    std::error_code ec;
    fs::remove(file, ec);
    return b;
}
JobOutcome outcome_from_bytes(std::uint64_t id, const char* data, std::size_t size) {
    const fs::path file = scratch_record(id);
    {
        std::ofstream out(file, std::ios::binary);
        out.write(data, static_cast<std::streamsize>(size));
        if (!out) throw_io_error("cannot write the received job record", file, errno);
    }
    JobOutcome o;
    try {
        o = read_job_record(file);
    } catch (...) {
        std::error_code ec;
        fs::remove(file, ec);
        throw;
    }
    std::error_code ec;
    fs::remove(file, ec);
    return o;
}

class MpiSession {
public:
    MpiSession() {
        int provided = 0;
        check(MPI_Init_thread(nullptr, nullptr, MPI_THREAD_SERIALIZED, &provided), "init");
        MPI_Comm_set_errhandler(MPI_COMM_WORLD, MPI_ERRORS_RETURN);
        MPI_Comm_rank(MPI_COMM_WORLD, &rank);
        MPI_Comm_size(MPI_COMM_WORLD, &size);
        if (provided < MPI_THREAD_SERIALIZED)
            throw std::runtime_error("MPI: the library does not support MPI_THREAD_SERIALIZED");
    }
    // After a rank was lost MPI_Finalize would wait for ever for the dead process (it
    // synchronises every rank): the live ones then leave without it, once everything is
    // written (mpirun --enable-recovery still ends the job; without recovery nobody gets here).
    ~MpiSession() {
        if (!skip_finalize) MPI_Finalize();
    }
    bool skip_finalize = false;
    MpiSession(const MpiSession&) = delete;
    MpiSession& operator=(const MpiSession&) = delete;
    int rank = 0, size = 1;
};

double timeout_seconds() {
    if (const char* v = std::getenv("VIBROSHEAR_MPI_TIMEOUT"); v != nullptr && std::atof(v) > 0) return std::atof(v);
    return 60.0;
}
constexpr auto heartbeat_every = std::chrono::seconds(2);
constexpr auto progress_every = std::chrono::seconds(1);

// ---------------------------------------------------------------------------------
// Rank 0: run_sweep's threads (one per slot of the whole MPI job) call Farm::run for each
// job; a job runs on the calling thread when rank 0 has a free slot, else on a free slot
// of a worker rank, the calling thread waiting for its reply. Only the main thread
// (Farm::serve) calls MPI.
class Farm {
public:
    Farm(std::vector<int> slots, double timeout)
        : slots_(slots), free_(slots), dispatched_(slots.size(), 0), alive_(slots.size(), true), heard_(slots.size(), Clock::now()), timeout_(timeout) {}

    std::optional<JobOutcome> run(const JobSpec& job, const std::optional<JobCheckpoint>& resume,
                                  const JobHooks& hooks) {
        for (;;) {
            const int rank = acquire();
            if (rank < 0) return std::nullopt;  // no rank left: the job is left to a rerun
            {
                std::lock_guard lock(mutex_);
                ++dispatched_[static_cast<std::size_t>(rank)];
            }
            if (rank == 0) {
                struct Release {
                    Farm& f;
                    ~Release() { f.release(0); }
                } release{*this};
                return run_job(job, resume, hooks);
            }
            // On a worker, which reads the job's checkpoint from the journal folder itself
            // (the latest: after a lost rank, the one that rank wrote last).
            auto req = std::make_shared<Request>();
            req->rank = rank;
            {
                std::lock_guard lock(mutex_);
                inflight_[job.id] = req;
                Bytes b;
                put(b, job.id);
                // The point and replica too: a job that a later round of an adaptive plan
                // added (sweep/plan/adaptive.hpp) is not in the workers' grid; they make it from these.
                put(b, job.scene.pressure);
                put(b, job.scene.frequency);
                put(b, job.scene.amplitude);
                put(b, static_cast<std::int64_t>(job.replica));
                outbox_.push_back({rank, tag_job, std::move(b)});
            }
            bool stop_sent = false;
            std::unique_lock lock(mutex_);
            for (;;) {
                wake_.wait_for(lock, std::chrono::milliseconds(200), [&] { return req->done || req->progressed; });
                if (req->done) break;
                if (req->progressed) {
                    req->progressed = false;
                    const auto step = req->step, total = req->total;
                    lock.unlock();
                    try {
                        if (hooks.progress) hooks.progress(step, total);
                    } catch (...) {  // the sweep abandons its running jobs (a second Ctrl-C)
                        lock.lock();
                        Bytes b;
                        put(b, job.id);
                        outbox_.push_back({rank, tag_stop_now, std::move(b)});
                        throw;  // the slot is freed when the worker replies
                    }
                    lock.lock();
                }
                if (!stop_sent && hooks.stop != nullptr && hooks.stop->load()) {
                    Bytes b;
                    put(b, job.id);
                    outbox_.push_back({rank, tag_stop, std::move(b)});
                    stop_sent = true;
                }
            }
            const Request r = *req;
            lock.unlock();
            switch (r.tag) {
            case tag_result: {
                JobOutcome o = outcome_from_bytes(job.id, r.bytes.data() + sizeof(std::uint64_t),
                                                  r.bytes.size() - sizeof(std::uint64_t));
                if (o.spec.id != job.id)
                    throw IoError("MPI: rank " + std::to_string(rank) + " returned the record of job " +
                                  id_hex(o.spec.id) + " for job " + id_hex(job.id));
                return o;
            }
            case tag_stopped: return std::nullopt;
            case tag_failed: throw std::runtime_error(r.text);
            case tag_io_failed: throw IoError(r.text);
            default: continue;  // lost with its rank: again, on another slot
            }
        }
    }

    // The MPI loop of rank 0's main thread, until finish() (the sweep returned).
    void serve() {
        for (;;) {
            bool busy = false;
            std::deque<Outgoing> out;
            bool ending = false;
            {
                std::lock_guard lock(mutex_);
                out.swap(outbox_);
                ending = finishing_;
            }
            for (const Outgoing& m : out) {
                if (!alive_[static_cast<std::size_t>(m.rank)]) continue;
                try {
                    send(m.rank, m.tag, m.bytes);
                } catch (const std::exception& e) {
                    lose(m.rank, e.what());
                }
                busy = true;
            }
            while (auto m = poll(MPI_ANY_SOURCE)) {
                receive(m->first.MPI_SOURCE, m->first.MPI_TAG, std::move(m->second));
                busy = true;
            }
            const auto now = Clock::now();
            for (std::size_t r = 1; r < alive_.size(); ++r)
                if (alive_[r] && std::chrono::duration<double>(now - heard_[r]).count() > timeout_)
                    lose(static_cast<int>(r), "no heartbeat for " + std::to_string(static_cast<int>(timeout_)) + " s");
            if (ending && out.empty()) break;
            if (!busy) std::this_thread::sleep_for(std::chrono::milliseconds(2));
        }
    }

    void finish() {
        {
            std::lock_guard lock(mutex_);
            finishing_ = true;
        }
        wake_.notify_all();
    }

    bool any_lost() const { return std::find(alive_.begin(), alive_.end(), false) != alive_.end(); }

    // "jobs started per rank: 2 2 2" (for the log).
    std::string dispatch_line() {
        std::lock_guard lock(mutex_);
        std::string s = "vibroshear: MPI: jobs started per rank:";
        for (int n : dispatched_) s += " " + std::to_string(n);
        return s;
    }

    // Tells every live worker to leave (after serve()). Nothing is sent to a dropped rank:
    // a send to a dead process would never complete, and MPI_Finalize would wait for it.
    void quit_all() {
        const Bytes lost{static_cast<char>(any_lost() ? 1 : 0)};
        for (std::size_t r = 1; r < alive_.size(); ++r)
            if (alive_[r]) {
                try {
                    send(static_cast<int>(r), tag_quit, lost);
                } catch (const std::exception&) {
                }
            }
    }

private:
    struct Request {
        int rank = 0;
        bool done = false, progressed = false;
        int tag = 0;  // the reply's, or 0 when lost with its rank
        std::string text;
        Bytes bytes;
        std::int64_t step = 0, total = 0;
    };
    struct Outgoing {
        int rank, tag;
        Bytes bytes;
    };

    // The rank of a free slot (the one with most free slots; ties to the lowest rank),
    // waiting for one; -1 when no live rank has slots.
    int acquire() {
        std::unique_lock lock(mutex_);
        for (;;) {
            int best = -1, any = 0;
            for (std::size_t r = 0; r < free_.size(); ++r) {
                if (!alive_[r]) continue;
                any += slots_[r];
                if (free_[r] > 0 && (best < 0 || free_[r] > free_[static_cast<std::size_t>(best)]))
                    best = static_cast<int>(r);
            }
            if (best >= 0) {
                --free_[static_cast<std::size_t>(best)];
                return best;
            }
            if (any == 0) return -1;
            wake_.wait(lock);
        }
    }
    void release(int rank) {
        {
            std::lock_guard lock(mutex_);
            ++free_[static_cast<std::size_t>(rank)];
        }
        wake_.notify_all();
    }

    void receive(int source, int tag, Bytes b) {
        std::lock_guard lock(mutex_);
        const auto r = static_cast<std::size_t>(source);
        if (r >= alive_.size() || !alive_[r]) return;
        heard_[r] = Clock::now();
        if (tag == tag_heartbeat) return;
        std::size_t pos = 0;
        const auto id = get<std::uint64_t>(b, pos);
        const auto it = inflight_.find(id);
        if (it == inflight_.end() || it->second->rank != source) return;
        Request& req = *it->second;
        if (tag == tag_progress) {
            req.step = get<std::int64_t>(b, pos);
            req.total = get<std::int64_t>(b, pos);
            req.progressed = true;
        } else {
            req.tag = tag;
            if (tag == tag_failed || tag == tag_io_failed) req.text.assign(b.begin() + static_cast<long>(pos), b.end());
            req.bytes = std::move(b);
            req.done = true;
            inflight_.erase(it);
            ++free_[r];
        }
        wake_.notify_all();
    }

    // A rank that fails a send or stops answering: its jobs are given back (to run again on
    // other slots, from the checkpoints it wrote), its slots dropped.
    void lose(int rank, const std::string& why) {
        std::lock_guard lock(mutex_);
        const auto r = static_cast<std::size_t>(rank);
        if (!alive_[r]) return;
        alive_[r] = false;
        int jobs = 0;
        for (auto it = inflight_.begin(); it != inflight_.end();) {
            if (it->second->rank == rank) {
                it->second->done = true;
                it->second->tag = 0;
                it = inflight_.erase(it);
                ++jobs;
            } else {
                ++it;
            }
        }
        free_[r] = 0;
        std::cerr << "\nvibroshear: MPI rank " << rank << " lost (" << why << "): its " << jobs
                  << " running jobs continue on other slots from their last checkpoints\n";
        wake_.notify_all();
    }

    std::mutex mutex_;
    std::condition_variable wake_;
    const std::vector<int> slots_;  // job slots per rank (rank 0: its own threads)
    std::vector<int> free_;         // free ones
    std::vector<int> dispatched_;   // jobs given to each rank (started or resumed there)
    std::vector<bool> alive_;
    std::vector<Clock::time_point> heard_;
    std::map<std::uint64_t, std::shared_ptr<Request>> inflight_;
    std::deque<Outgoing> outbox_;
    bool finishing_ = false;
    const double timeout_;
};

// ---------------------------------------------------------------------------------
// A worker rank: `threads` threads each running one job at a time, as rank 0 sends them;
// the main thread does the MPI (replies, progress, heartbeats).
std::atomic<bool> worker_stop{false};    // stop running jobs at their next checkpoints
std::atomic<bool> worker_abandon{false};  // abandon them at once
std::atomic<int> worker_signals{0};

extern "C" void on_worker_signal(int) {
    const int n = ++worker_signals;
    worker_stop = true;
    if (n == 2) worker_abandon = true;
    if (n >= 3) ::_exit(3);
}

struct Abandon {};

// Returns true when rank 0 said a rank was lost (then MPI_Finalize must be skipped).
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

// The resolved config and output path, hashed: every rank must run the same sweep.
std::uint64_t sweep_hash(const SweepConfig& config, const fs::path& out) {
    return fnv1a64(config.resolved.dump() + "\n" + fs::absolute(out).lexically_normal().string());
}

std::optional<SweepReport> run_mpi(const SweepConfig& config, const fs::path& out, SweepOptions options) {
    MpiSession mpi;
    const int threads = options.threads > 0 ? options.threads : omp_get_max_threads();
    if (mpi.size == 1) return run_sweep(config, out, options);

    struct Hello {
        std::uint64_t hash;
        std::int64_t threads;
    };
    const Hello mine{sweep_hash(config, out), threads};
    std::vector<Hello> all(static_cast<std::size_t>(mpi.size));
    check(MPI_Gather(&mine, sizeof(Hello), MPI_BYTE, all.data(), sizeof(Hello), MPI_BYTE, 0, MPI_COMM_WORLD),
          "gather");
    if (mpi.rank != 0) {
        mpi.skip_finalize = run_worker(config, out, threads);
        return std::nullopt;
    }

    std::vector<int> slots;
    std::string mismatch;
    for (std::size_t r = 0; r < all.size(); ++r) {
        slots.push_back(static_cast<int>(all[r].threads));
        if (all[r].hash != mine.hash && mismatch.empty())
            mismatch = "MPI rank " + std::to_string(r) + " was started with another config or --out than rank 0 "
                       "(every rank must read the same config and write the same --out path)";
    }
    Farm farm(slots, timeout_seconds());
    std::optional<SweepReport> report;
    std::exception_ptr error;
    if (!mismatch.empty()) {
        error = std::make_exception_ptr(std::runtime_error(mismatch));
    } else {
        const int total = std::accumulate(slots.begin(), slots.end(), 0);
        std::cerr << "vibroshear: MPI: " << mpi.size << " ranks, " << total << " job slots (" << threads
                  << " threads on rank 0)\n";
        options.threads = total;
        options.run_job = [&farm](const JobSpec& job, const std::optional<JobCheckpoint>& resume,
                                  const JobHooks& hooks) { return farm.run(job, resume, hooks); };
        std::thread sweep([&] {
            try {
                report = run_sweep(config, out, options);
            } catch (...) {
                error = std::current_exception();
            }
            farm.finish();
        });
        try {
            farm.serve();
        } catch (...) {
            if (!error) error = std::current_exception();
            farm.finish();
            request_stop();
            sweep.join();  // the jobs on rank 0 stop at their checkpoints; remote ones are lost
            farm.quit_all();
            std::rethrow_exception(error);
        }
        sweep.join();
        if (!error) std::cerr << farm.dispatch_line() << "\n";
    }
    farm.quit_all();
    mpi.skip_finalize = farm.any_lost();
    if (error) std::rethrow_exception(error);
    return report;
}

}  // namespace
#endif  // VIBROSHEAR_HAVE_MPI

std::optional<SweepReport> run_sweep_distributed(const SweepConfig& config, const fs::path& out, SweepOptions options,
                                                 const Shard& shard) {
    const SweepConfig used = shard.any() ? shard_config(config, shard) : config;
    if (shard.any())
        options.select_jobs = [shard, &config](std::vector<JobSpec> jobs) { return shard_jobs(config, jobs, shard); };
#ifdef VIBROSHEAR_HAVE_MPI
    if (mpi_launched()) return run_mpi(used, out, std::move(options));
#else
    if (mpi_launched() && launched_size() > 1)
        throw std::runtime_error("this vibroshear was built without MPI (CMake option VIBROSHEAR_MPI, on when "
                                 "libopenmpi-dev is installed): under mpirun each of the " +
                                 std::to_string(launched_size()) +
                                 " ranks would run the whole sweep; rebuild with MPI, or run without mpirun");
#endif
    return run_sweep(used, out, options);
}

}  // namespace vibroshear
