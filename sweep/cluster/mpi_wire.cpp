// The MPI farm's messages and calls (see mpi_wire.hpp).
#include "sweep/cluster/mpi_wire.hpp"

#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>

#include "sweep/io/io_error.hpp"
#include "sweep/io/job_record.hpp"
#include "sweep/plan/grid.hpp"

namespace fs = std::filesystem;

namespace vibroshear::mpi {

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

namespace {

// A file name in the local temporary folder, unique within this process, for a record's bytes.
fs::path scratch_record(std::uint64_t id) {
    static std::atomic<int> counter{0};
    return fs::temp_directory_path() /
           ("vibroshear-" + std::to_string(::getpid()) + "-" + std::to_string(counter++) + "-" + id_hex(id) + ".h5");
}

}  // namespace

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

double timeout_seconds() {
    if (const char* v = std::getenv("VIBROSHEAR_MPI_TIMEOUT"); v != nullptr && std::atof(v) > 0) return std::atof(v);
    return 60.0;
}

}  // namespace vibroshear::mpi
