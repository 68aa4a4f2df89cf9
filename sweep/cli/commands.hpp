// The subcommands of the command line, by group. Each adds itself and its options to the
// app (add_*_command, called by main in the order of the help), binding them to a struct
// of its arguments, and runs from that struct (*_command), returning the exit status or
// throwing: main (sweep/cli/main.cpp) turns exceptions into exit statuses. Those that
// write a results file take the Provenance that main makes of the command line.
#pragma once

#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "sweep/io/provenance.hpp"
#include "sweep/run/bench.hpp"
#include "sweep/run/preflight.hpp"
#include "sweep/run/rewindow.hpp"

namespace vibroshear::cli {

// sweep, merge (sweep_commands.cpp).
struct SweepArgs {
    std::string config_file, out, progress = "auto", shard;
    int threads = 0;
    double progress_interval = 300;
    bool verbose = false;
};
CLI::App* add_sweep_command(CLI::App& app, SweepArgs& a);
// 0 every job finished, 2 some failed, 3 interrupted; 0 on an MPI worker rank (rank 0 reports).
int sweep_command(const SweepArgs& a, const Provenance& provenance);

struct MergeArgs {
    std::string out;
    std::vector<std::string> shards;
};
CLI::App* add_merge_command(CLI::App& app, MergeArgs& a);
int merge_command(const MergeArgs& a, const Provenance& provenance);

// rewindow, export, status (results_commands.cpp).
struct RewindowArgs {
    std::string source, out;
    RewindowOptions options;
};
CLI::App* add_rewindow_command(CLI::App& app, RewindowArgs& a);
int rewindow_command(const RewindowArgs& a, const Provenance& provenance);

struct ExportArgs {
    std::string results, csv;
    bool points = false, boundaries = false;
};
CLI::App* add_export_command(CLI::App& app, ExportArgs& a);
int export_command(const ExportArgs& a);

struct StatusArgs {
    std::string results;
};
CLI::App* add_status_command(CLI::App& app, StatusArgs& a);
int status_command(const StatusArgs& a);

// check, bench (check_commands.cpp).
struct CheckArgs {
    std::string config_file;
    int threads = 0;
    double ns_per_particle_step = bench_ns_per_particle_step;
    const CLI::Option* ns_option = nullptr;  // --ns-per-particle-step: given or the default
    bool show_config = false;
};
CLI::App* add_check_command(CLI::App& app, CheckArgs& a);
int check_command(const CheckArgs& a);

struct BenchArgs {
    BenchOptions options;
    std::string law = "linear";
    std::string stiffness;  // empty: the default scene's; "auto" or a number
};
CLI::App* add_bench_command(CLI::App& app, BenchArgs& a);
int bench_command(BenchArgs& a);  // sets a.options.scene from law and stiffness

}  // namespace vibroshear::cli
