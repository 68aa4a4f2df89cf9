// `vibroshear rewindow SOURCE.h5 --window W [--skip S] --out NEW.h5`: a finished sweep's
// results as its jobs would give them with a transient S longer and a production window W,
// from the samples its journal keeps (SOURCE.h5.journal/jobs/), without running anything.
//
// A job's run is deterministic and its samples are averages over fixed intervals from the
// start of production, so the samples of the window [S, S + W) of a run are the samples a
// run of transient T + S and production W takes on the same trajectory: this is that
// run's analysis, bit for bit (tested against run_job). It is the same state point with
// another seed than a fresh sweep of those settings would draw (a job's seed follows from
// its identity, which includes its run lengths), so what it measures is the settings'
// effect on this very sample: how much a shorter window or a longer transient moves mu,
// H_bar and sigma_H/H_bar, and whether the shorter window's error bars cover the longer
// one's values (README, "What accuracy costs in time").
//
// S is rounded to whole samples (run.sample_interval in steps of the job's dt), W to whole
// vibration periods as a run rounds run.production. The derived file's config is the
// source's with run.transient + S and run.production W (run.target_error off, no energy
// account and no snapshots: the energy account is kept over a whole window only); each
// job keeps its source seed, its steps are those of the shorter run, its wall time the
// source's scaled by them, and its max_overlap is the source run's (over the longer run:
// an upper bound), except for a job that failed after the new window's end, which in the
// shorter run finished: its max_overlap is that of its kept samples.
#pragma once

#include <filesystem>
#include <string>

#include <nlohmann/json.hpp>

#include "sweep/config/job.hpp"
#include "sweep/io/provenance.hpp"

namespace vibroshear {

struct RewindowOptions {
    double skip = 0.0;    // S: d/V of the source's window added to the transient
    double window = 0.0;  // W: the new production window, d/V (> 0)
};

// The source's resolved config (its journal's config.json) with run.transient + skip and
// run.production = window, run.target_error and run.max_production 0, output.energy off and
// no snapshots. Throws std::invalid_argument naming the key when run.production is a
// setting axis of the source (its combinations would collapse into one), or the options
// are out of range (skip < 0, window <= 0, not finite).
nlohmann::json rewindow_config(const nlohmann::json& source, const RewindowOptions& options);

// One job over the later, shorter window of its own run. `spec`: the job of the derived
// config (its run lengths) with the source's seed. Throws std::invalid_argument naming the
// job when the source's window has fewer samples than skip + window need, or its time
// step is not the one `spec` gives (the record is not of this scene).
JobOutcome rewindow_outcome(const JobOutcome& source, const JobSpec& spec, double skip);

struct RewindowReport {
    int jobs = 0;          // in the grid
    int rewindowed = 0;    // jobs in the new file
    int failed = 0;        // of them, failed within the new run
    int now_finished = 0;  // failed in the source after the new window's end: finished here
    int missing = 0;       // jobs of the grid the source has not finished (not in the new file)
    std::string summary_line() const;
};

// Writes `out` (a new results file, no journal) from `source`'s journal; the file records
// `provenance` with derived_from set to the source and the options. Throws
// std::invalid_argument (bad options, a job too short, `out` existing or being the source)
// or std::runtime_error (no journal, a damaged record) naming the file; nothing is written
// then.
RewindowReport rewindow(const std::filesystem::path& source, const std::filesystem::path& out,
                        const RewindowOptions& options, const Provenance& provenance);

}  // namespace vibroshear
