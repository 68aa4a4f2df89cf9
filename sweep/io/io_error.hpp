// I/O errors of the journal and the results file (a folder not writable, a disk full):
// not a fault of any job. A sweep that meets one stops cleanly, records no job as failed,
// and resumes once the cause is fixed (sweep/cli/main.cpp: exit status 4).
#pragma once

#include <filesystem>
#include <functional>
#include <stdexcept>
#include <string>

namespace vibroshear {

// what(): "<what> <path>: <OS error>", e.g.
// "cannot write /data/q.h5.journal/jobs/1f...h5.tmp: No space left on device".
struct IoError : std::runtime_error {
    using std::runtime_error::runtime_error;
};

// Throws IoError("<what> <path>: strerror(err)").
[[noreturn]] void throw_io_error(const std::string& what, const std::filesystem::path& path, int err);

// Test hook (tests/test_faults_journal.cpp, tests/test_faults_cli.cpp): when the environment variable
// VIBROSHEAR_TEST_IO_FAULT holds "<substring>" or "<substring>:<ERRNO name>" (ENOSPC,
// EACCES, EIO, EROFS; default ENOSPC), every write of the journal or the results file
// whose path contains <substring> fails with that error, as a full disk would. Unset in
// normal use; read once.
void injected_io_fault(const std::filesystem::path& path);

// The one atomic write of the program (job records, checkpoints, the journal's config,
// the results file, CSV tables, snapshots): `write(tmp)` writes the whole new content to
// the temporary file tmp = `path`.tmp (in whatever way it likes: raw bytes, the HDF5
// library, a stream); then tmp is fsync'ed and renamed over `path`, and the folder
// fsync'ed. `path` holds either its previous content or the new one, never a part. On any
// failure (an exception from `write`, a failed sync or rename) the temporary file is
// removed and IoError names the path and the cause. Honours injected_io_fault(tmp).
void write_atomically(const std::filesystem::path& path,
                      const std::function<void(const std::filesystem::path& tmp)>& write);

// write_atomically with `bytes` as the content.
void write_file_atomically(const std::filesystem::path& path, const std::string& bytes);

}  // namespace vibroshear
