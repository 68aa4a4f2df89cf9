// The subcommands that run sweeps: `vibroshear sweep` (a sweep, a shard's share, or an MPI
// run of it) and `vibroshear merge` (the shards joined into one results file).
#include "sweep/cli/commands.hpp"

#include <unistd.h>

#include <algorithm>
#include <csignal>
#include <cstring>
#include <filesystem>
#include <iostream>
#include <optional>

#include "sweep/cli/cli_support.hpp"
#include "sweep/cluster/distributed.hpp"
#include "sweep/cluster/merge.hpp"
#include "sweep/config/config.hpp"
#include "sweep/plan/grid.hpp"
#include "sweep/run/journal.hpp"
#include "sweep/run/sweep.hpp"

namespace vibroshear::cli {

namespace {

// First signal: stop at the jobs' next checkpoints. Second: abandon the running jobs at
// once (each loses its progress since its last checkpoint; what is recorded stays).
// Third: leave at once (every journal and results write is atomic, so nothing is torn).
extern "C" void on_signal(int) {
    const int n = vibroshear::request_stop();
    const auto say = [](const char* text) { [[maybe_unused]] const auto r = ::write(2, text, std::strlen(text)); };
    if (n == 1) say("\nvibroshear: stopping at the jobs' next checkpoints (again: stop now)\n");
    else if (n == 2) say("\nvibroshear: stopping now: running jobs lose their progress since their last checkpoint (again: quit at once)\n");
    else ::_exit(3);
}

}  // namespace

CLI::App* add_sweep_command(CLI::App& app, SweepArgs& a) {
    auto* sweep = app.add_subcommand("sweep", "Run a sweep, or resume it when FILE.h5 exists");
    sweep->add_option("config", a.config_file, "Sweep config (JSON)")->required()->check(existing_file());
    sweep->add_option("--out", a.out, "Results file (HDF5)")->required();
    sweep->add_option("--threads", a.threads, "Threads (default: all cores)")->check(number_rule(false));
    sweep->add_option("--progress", a.progress,
                      "Progress on stderr: a live line on a terminal; elsewhere one line per finished job and the "
                      "summary every --progress-interval seconds (never: none)")
        ->check(CLI::IsMember({"auto", "always", "never"}));
    sweep->add_option("--progress-interval", a.progress_interval,
                      "Seconds between summary lines when stderr is not a terminal")
        ->check(number_rule(true));
    sweep->add_option("--shard", a.shard,
                      "Run only the I-th of N cost-balanced shares of the jobs (I/N, I from 1 to N) into --out and "
                      "its own journal; join the shards with `vibroshear merge`");
    sweep->add_flag("--verbose", a.verbose,
                    "At the end, also where this run's time went: the engine, checkpoints, the jobs' rest, outside "
                    "the jobs (docs/performance.md)");
    sweep->footer("Exit status: 0 every job finished; 1 bad input (config, command line, --out a directory, in a "
                  "folder that does not exist or cannot be written): nothing run; 2 some jobs failed; 3 interrupted "
                  "(run the same command again to resume); 4 I/O error (disk full, the journal not writable): the "
                  "sweep stopped cleanly, no job recorded as failed; the same command resumes once it is fixed.");
    return sweep;
}

int sweep_command(const SweepArgs& a, const Provenance& provenance) {
    using namespace vibroshear;
    const SweepConfig config = load_config(a.config_file);
    for (const auto& w : duplicate_grid_values(config)) std::cerr << "vibroshear: warning: " << w << "\n";
    check_results_path(a.out);  // "--out X is a directory", ...
    check_output_path("--out", a.out);
    SweepOptions options;
    options.threads = a.threads;
    options.progress = a.progress == "always" ? ProgressMode::always
                       : a.progress == "never" ? ProgressMode::never
                                               : ProgressMode::automatic;
    options.progress_interval = a.progress_interval;
    options.provenance = provenance;
    std::signal(SIGINT, on_signal);
    std::signal(SIGTERM, on_signal);
    // A --shard's share, an MPI run (under mpirun), or the plain sweep: sweep/cluster/distributed.hpp.
    const std::optional<SweepReport> ran =
        run_sweep_distributed(config, a.out, options, a.shard.empty() ? Shard{} : parse_shard(a.shard));
    if (!ran) return 0;  // an MPI worker rank: rank 0 reports
    const SweepReport& report = *ran;
    for (const auto& f : report.failures) std::cerr << "vibroshear: failed: " << f << "\n";
    std::cerr << report.summary_line() << "\n";
    if (a.verbose && report.timing.in_jobs > 0) std::cerr << report.timing.line() << "\n";
    if (report.interrupted) return 3;
    return report.failed > 0 ? 2 : 0;
}

CLI::App* add_merge_command(CLI::App& app, MergeArgs& a) {
    auto* merge = app.add_subcommand("merge", "Join the results files of --shard runs into one results file");
    merge->add_option("out", a.out, "Results file to write (HDF5), with its journal")->required();
    merge->add_option("shards", a.shards, "The shards' results files (each next to its .journal)")->required();
    merge->footer("Exit status: 0 every job finished; 1 bad input (nothing written); 2 some jobs failed; 3 some jobs "
                  "missing (the file holds what the shards have); 4 I/O error while writing OUT (the shards are only "
                  "read: fix the cause and run the same command again).");
    return merge;
}

// vibroshear merge OUT.h5 SHARD.h5...: 0 every job finished, 2 some failed, 3 some missing
// (the file holds what the shards have, as an interrupted sweep's does).
int merge_command(const MergeArgs& a, const Provenance& provenance) {
    using namespace vibroshear;
    check_output_path("merge: OUT", a.out);
    const MergeReport report = merge_shards(a.out, std::vector<std::filesystem::path>(a.shards.begin(), a.shards.end()),
                                            provenance);
    for (const auto& w : report.warnings) std::cerr << "vibroshear merge: warning: " << w << "\n";
    const std::size_t shown = std::min<std::size_t>(report.missing.size(), 20);
    for (std::size_t k = 0; k < shown; ++k) std::cerr << "vibroshear merge: missing: " << report.missing[k] << "\n";
    if (report.missing.size() > shown)
        std::cerr << "vibroshear merge: ... and " << report.missing.size() - shown << " more missing\n";
    std::cerr << report.summary_line() << "\n";
    if (!report.missing.empty()) return 3;
    return report.failed > 0 ? 2 : 0;
}

}  // namespace vibroshear::cli
