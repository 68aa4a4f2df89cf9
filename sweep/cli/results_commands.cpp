// The subcommands that read what a sweep wrote: `vibroshear rewindow` (its results over a
// later, shorter window), `vibroshear export` (a table as CSV) and `vibroshear status`
// (what its journal says).
#include "sweep/cli/commands.hpp"

#include <iostream>

#include "sweep/cli/cli_support.hpp"
#include "sweep/io/export.hpp"
#include "sweep/run/rewindow.hpp"
#include "sweep/run/status.hpp"

namespace vibroshear::cli {

CLI::App* add_rewindow_command(CLI::App& app, RewindowArgs& a) {
    auto* rewindow = app.add_subcommand(
        "rewindow", "A finished sweep's results over a shorter window of each run (after a longer transient), "
                    "from the samples its journal keeps: nothing is run");
    rewindow->add_option("results", a.source, "Results file of the sweep (next to its .journal)")
        ->required()->check(existing_file());
    rewindow->add_option("--window", a.options.window, "the new production window, d/V (whole periods)")
        ->required()->check(number_rule(true));
    rewindow->add_option("--skip", a.options.skip,
                         "d/V of each job's window added to its transient (whole samples; default 0)")
        ->check(number_rule(false));
    rewindow->add_option("--out", a.out, "Results file to write (HDF5; must not exist)")->required();
    return rewindow;
}

int rewindow_command(const RewindowArgs& a, const Provenance& provenance) {
    check_output_path("rewindow: --out", a.out);
    std::cout << vibroshear::rewindow(a.source, a.out, a.options, provenance).summary_line() << std::endl;
    return 0;
}

CLI::App* add_export_command(CLI::App& app, ExportArgs& a) {
    auto* exp = app.add_subcommand("export", "Export the phase-diagram table of a results file");
    exp->add_option("results", a.results, "Results file (HDF5)")->required()->check(existing_file());
    exp->add_option("--csv", a.csv, "CSV table to write (and its sidecar CSV.json); - for standard output")->required();
    exp->add_flag("--points", a.points, "One row per state point (replicas combined) instead of one per job");
    exp->add_flag("--boundaries", a.boundaries,
                  "One row per (p, A) and phase boundary: its bracket in u and status (/boundaries)")
        ->excludes("--points");
    return exp;
}

int export_command(const ExportArgs& a) {
    if (a.csv != "-") check_output_path("export: --csv", a.csv);
    vibroshear::export_csv(a.results, a.csv,
                           a.points       ? vibroshear::Table::points
                           : a.boundaries ? vibroshear::Table::boundaries
                                          : vibroshear::Table::jobs);
    return 0;
}

CLI::App* add_status_command(CLI::App& app, StatusArgs& a) {
    auto* status = app.add_subcommand(
        "status", "Say what a sweep has done: jobs finished, failed, running, interrupted and left (from its journal; "
                  "safe while the sweep runs)");
    status->add_option("results", a.results, "Results file of the sweep (OUT.h5) or its journal (OUT.h5.journal)")
        ->required();
    return status;
}

int status_command(const StatusArgs& a) {
    std::cout << vibroshear::sweep_status(a.results).text();
    return 0;
}

}  // namespace vibroshear::cli
