// The journal of a sweep: a folder next to the results file (FILE.h5.journal/) that
// makes a sweep safe to kill at any moment.
//
//   config.json        the resolved config the sweep was started with
//   jobs/<id>.h5       one record per finished job (written to a temporary name, renamed)
//   checkpoints/<id>   the last checkpoint of each running job (atomic, checksummed)
//   lock               held (flock) while a sweep runs, so two cannot share a file
//
// The results file is a pure function of the config and the job records: it is rebuilt
// from them, written to a temporary name and renamed, so it is never half-written.
#pragma once

#include <filesystem>
#include <map>
#include <optional>
#include <vector>

#include "sweep/checkpoint.hpp"
#include "sweep/config.hpp"
#include "sweep/job.hpp"
#include "sweep/summary.hpp"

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

    // Non-empty when the config differs from the journal's in run.replicas only:
    // "run.replicas: 1 -> 4". The journal then takes the new config; the finished
    // replicas it keeps are reused (their identities do not depend on the count).
    const std::string& replicas_change() const { return replicas_change_; }
    const std::filesystem::path& results() const { return results_; }

    // Finished jobs on record, by id.
    std::map<std::uint64_t, JobOutcome> finished() const;
    void record(const JobOutcome& outcome);  // atomically; then drops the job's checkpoint

    std::optional<JobCheckpoint> checkpoint(std::uint64_t id) const;
    void save_checkpoint(const JobCheckpoint& checkpoint);

    std::filesystem::path snapshot_folder() const { return folder_ / "snapshots"; }

    // Rebuilds the results file from the records of `jobs` that are finished (in the
    // order of `jobs`): written to a temporary name, then renamed over the old file.
    // Returns the summary written.
    SweepSummary rebuild_results(const SweepConfig& config, const std::vector<JobSpec>& jobs) const;

private:
    std::filesystem::path results_, folder_;
    std::string replicas_change_;
    int lock_fd_ = -1;
};

// The journal folder of a results file.
std::filesystem::path journal_folder(const std::filesystem::path& results);

}  // namespace vibroshear
