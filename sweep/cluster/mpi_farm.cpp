// Rank 0 of an MPI run: the farm that gives run_sweep's jobs to free slots on every rank
// (see mpi_farm.hpp and docs/cluster.md).
#include "sweep/cluster/mpi_farm.hpp"

#include <omp.h>

#include <algorithm>
#include <condition_variable>
#include <deque>
#include <exception>
#include <iostream>
#include <map>
#include <memory>
#include <mutex>
#include <numeric>
#include <string>
#include <thread>

#include "sweep/cluster/mpi_wire.hpp"
#include "sweep/cluster/mpi_worker.hpp"
#include "sweep/io/io_error.hpp"
#include "sweep/plan/grid.hpp"
#include "sweep/run/checkpoint.hpp"
#include "sweep/run/job_runner.hpp"

namespace fs = std::filesystem;

namespace vibroshear::mpi {

namespace {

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

// The resolved config and output path, hashed: every rank must run the same sweep.
std::uint64_t sweep_hash(const SweepConfig& config, const fs::path& out) {
    return fnv1a64(config.resolved.dump() + "\n" + fs::absolute(out).lexically_normal().string());
}

}  // namespace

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

}  // namespace vibroshear::mpi
