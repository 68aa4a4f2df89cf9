// The journal of a sweep: a folder next to the results file (FILE.h5.journal/) that
// makes a sweep safe to kill at any moment.
//
//   config.json        the resolved config the sweep was started with
//   jobs/<id>.h5       one record per finished job (written to a temporary name, renamed)
//   checkpoints/<id>   the last checkpoint of each running job (atomic, checksummed)
//   lock               held (flock) while a sweep runs, so two cannot share a file; taken
//                      before config.json is written; holds "<pid> <host>" of its holder
//   running/<id>       a mark per job started and not yet recorded (its point, one line)
//   rejected/          records and checkpoints set aside as not trustworthy (damaged, altered,
//                      another job's), each with its reason said on stderr; kept for inspection
//
// The results file is a pure function of the config and the job records: it is rebuilt
// from them, written to a temporary name and renamed, so it is never half-written.
#pragma once

#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "sweep/config/config.hpp"
#include "sweep/config/job.hpp"
#include "sweep/io/provenance.hpp"
#include "sweep/run/checkpoint.hpp"
#include "sweep/stats/summary.hpp"

namespace vibroshear {

class Journal {
public:
    // Opens the journal of `results` (creating it for a new sweep). Refuses, with a
    // message that says what changed, when it was started with another config (except
    // for run.replicas, which may change: see replicas_change); refuses to overwrite a
    // results file that has no journal; refuses a journal in use.
    Journal(const std::filesystem::path& results, const SweepConfig& config);
    ~Journal();
    Journal(const Journal&) = delete;
    Journal& operator=(const Journal&) = delete;

    const std::filesystem::path& folder() const { return folder_; }

    // Non-empty when the config grows the journal's sweep: it differs in run.replicas or in
    // the grid's axes only, and every job of the journal's config (of the replicas the new
    // one keeps) is a job of the new one, identity for identity. The changes, "key: old ->
    // new" joined by "; ". The journal then takes the new config; the finished jobs are
    // reused as they are (their identities do not depend on the grid or the replica count),
    // records of dropped replicas stay unused. Any other change is refused, listing every
    // changed key with its old and new value.
    const std::string& growth() const { return growth_; }
    const std::filesystem::path& results() const { return results_; }

    // Finished jobs on record, by id. A record that does not read whole, fails its
    // checksum, or whose parameters do not give its identity (job_identity with the sweep
    // seed) is moved to rejected/ with the reason on stderr, and left out: its job runs again.
    std::map<std::uint64_t, JobOutcome> finished() const;
    // Atomically (temporary file, fsync, rename); then drops the job's checkpoint. Throws
    // IoError when it cannot write.
    void record(const JobOutcome& outcome);

    // The job's last checkpoint, if any and if it is the job's (checkpoint_problem): a
    // damaged or foreign one is moved to rejected/ with the reason, and nullopt returned
    // (the job starts over; not a failure).
    std::optional<JobCheckpoint> checkpoint(const JobSpec& job) const;
    void save_checkpoint(const JobCheckpoint& checkpoint);  // atomically; IoError when it cannot
    // Marks the job as started (running/<id>, which says its point); record() drops the
    // mark, a new run on the journal drops those a killed run left. For `vibroshear status`.
    void mark_running(const JobSpec& job);

    std::filesystem::path snapshot_folder() const { return folder_ / "snapshots"; }

    // Rebuilds the results file from the records of `jobs` that are finished (in the
    // order of `jobs`), with the root attributes of `provenance`: written to a temporary
    // name, then renamed over the old file. Returns the summary written.
    // With a cache (one per sweep), each job's statistics are computed once across rebuilds.
    SweepSummary rebuild_results(const SweepConfig& config, const std::vector<JobSpec>& jobs,
                                 const Provenance& provenance, JobSummaryCache* cache = nullptr) const;

private:
    void open_locked(const SweepConfig& config, const std::filesystem::path& config_file);
    // Moves a journal file to rejected/ (a numbered name if taken) and says so on stderr.
    void set_aside(const std::filesystem::path& file, const std::string& reason) const;

    std::filesystem::path results_, folder_;
    std::uint64_t seed_ = 0;
    std::string growth_;
    int lock_fd_ = -1;
};

// Why a checkpoint cannot continue `job` ("it is the checkpoint of job ..., not of ...",
// another number of spheres, a step that is not one of the job's checkpoint steps, samples
// that do not match its step); empty when it can.
std::string checkpoint_problem(const JobSpec& job, const JobCheckpoint& checkpoint);

// Why the job record `file` holding `outcome` is not to be trusted as a record of the sweep
// seeded `sweep_seed` (its file name is not its identity, its parameters do not give that
// identity, its seed or reference flag is not its job's); empty when it is. The journal,
// `merge` and `rewindow` judge records by it.
std::string job_record_problem(const std::filesystem::path& file, const JobOutcome& outcome, std::uint64_t sweep_seed);

// Refuses (std::invalid_argument naming the path) a results path that is a directory,
// whose folder does not exist or is not a folder, or that exists and is not a file.
void check_results_path(const std::filesystem::path& results);

// "p=1 f=0.5 A=1" and " replica k" for k > 0: a job's point, in messages.
std::string describe_job(const JobSpec& job);

// The journal folder of a results file.
std::filesystem::path journal_folder(const std::filesystem::path& results);

// The resolved config a journal was started with (`folder`/config.json) as written, with
// a shard's key if it has one; nullopt when the folder has none. Throws std::runtime_error
// naming the file when it does not parse. The journal, `status`, `merge` and `rewindow`
// read it through this.
std::optional<nlohmann::json> read_journal_config(const std::filesystem::path& folder);

}  // namespace vibroshear
