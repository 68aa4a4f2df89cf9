// The MPI farm's messages (docs/cluster.md): their tags, values and job outcomes as bytes,
// the few MPI calls the farm makes (each failure a std::runtime_error) and the MPI session
// of a process. Used by rank 0's farm (mpi_farm.cpp) and the worker ranks (mpi_worker.cpp);
// built with VIBROSHEAR_MPI only.
#pragma once

#include <mpi.h>

#include <chrono>
#include <cstdint>
#include <cstring>
#include <optional>
#include <stdexcept>
#include <utility>
#include <vector>

#include "sweep/config/job.hpp"

namespace vibroshear::mpi {

using Clock = std::chrono::steady_clock;
using Bytes = std::vector<char>;

// Messages (MPI tags). Rank 0 -> worker: job (id), stop (id: at its next checkpoint),
// stop_now (id: abandon at once), quit. Worker -> rank 0: the reply to a job (id, then
// the record's bytes, or the reason), progress (id, step, total), heartbeat.
enum Tag : int {
    tag_job = 2, tag_stop = 3, tag_stop_now = 4, tag_quit = 5,
    tag_result = 10, tag_stopped = 11, tag_failed = 12, tag_io_failed = 13, tag_progress = 14, tag_heartbeat = 15,
};

// A value appended to a message, and read from it at `pos` (advanced), as its bytes.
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

// Throws std::runtime_error("MPI: <what>: <MPI's error string>") unless rc is MPI_SUCCESS.
void check(int rc, const char* what);
void send(int rank, int tag, const Bytes& b);
// A received message, if one is waiting (from `source`, or any).
std::optional<std::pair<MPI_Status, Bytes>> poll(int source);

// A JobOutcome travels as the bytes of its job record (sweep/io/job_record.cpp: every field,
// doubles bitwise, checksummed), through a file in the local temporary folder.
Bytes outcome_bytes(const JobOutcome& o);
JobOutcome outcome_from_bytes(std::uint64_t id, const char* data, std::size_t size);

// MPI for the life of this object: MPI_Init_thread (MPI_THREAD_SERIALIZED: one thread calls
// MPI at a time), errors returned rather than fatal, this process's rank and the size.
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

// Seconds without a heartbeat before a rank is dropped: VIBROSHEAR_MPI_TIMEOUT, default 60.
double timeout_seconds();
inline constexpr auto heartbeat_every = std::chrono::seconds(2);
inline constexpr auto progress_every = std::chrono::seconds(1);

}  // namespace vibroshear::mpi
