// vibroshear: the command line. The only place where exceptions become exit codes.
//   0  everything asked for was done
//   1  bad input (config, arguments, files): nothing was run
//   2  the sweep ran, but some jobs failed (see the last line and the results file)
//   3  interrupted (signal): the same command resumes
#include <csignal>
#include <cstdio>
#include <iostream>

#include <CLI/CLI.hpp>

#include "sweep/bench.hpp"
#include "sweep/config.hpp"
#include "sweep/export.hpp"
#include "sweep/grid.hpp"
#include "sweep/sweep.hpp"

#include "vibroshear_version.hpp"  // generated: VIBROSHEAR_VERSION, VIBROSHEAR_GIT_COMMIT

namespace {

extern "C" void on_signal(int) { vibroshear::request_stop(); }

int sweep_command(const std::string& config_file, const std::string& out, int threads, const std::string& progress) {
    using namespace vibroshear;
    const SweepConfig config = load_config(config_file);
    SweepOptions options;
    options.threads = threads;
    options.progress = progress == "always" ? ProgressMode::always
                       : progress == "never" ? ProgressMode::never
                                             : ProgressMode::automatic;
    std::signal(SIGINT, on_signal);
    std::signal(SIGTERM, on_signal);
    const SweepReport report = run_sweep(config, out, options);
    for (const auto& f : report.failures) std::cerr << "vibroshear: failed: " << f << "\n";
    std::cerr << report.summary_line() << "\n";
    if (report.interrupted) return 3;
    return report.failed > 0 ? 2 : 0;
}

int check_command(const std::string& config_file) {
    using namespace vibroshear;
    const SweepConfig config = load_config(config_file);
    const auto jobs = expand_grid(config);
    double cost = 0, worst = 0;
    for (const auto& j : jobs) cost += job_cost(j), worst += job_cost_max(j);
    std::cout << config_file << ": valid, " << jobs.size() << " jobs, " << cost << " particle-steps\n";
    if (config.run.target_error > 0)  // adaptive production: cost counts the base windows
        std::cout << "adaptive production (run.target_error " << config.run.target_error << "): at most " << worst
                  << " particle-steps if every job runs to run.max_production (" << config.run.max_production
                  << " d/V)\n";
    return 0;
}

}  // namespace

int main(int argc, char** argv) {
    CLI::App app{"vibroshear: parameter sweeps of DEM simulations of vibrated granular shear flows"};
    app.require_subcommand(1);
    app.set_version_flag("--version", std::string(VIBROSHEAR_VERSION) + " (" + VIBROSHEAR_GIT_COMMIT + ")");

    std::string config_file, out, progress = "auto", results, csv;
    int threads = 0;
    auto* sweep = app.add_subcommand("sweep", "Run a sweep, or resume it when FILE.h5 exists");
    sweep->add_option("config", config_file, "Sweep config (JSON)")->required()->check(CLI::ExistingFile);
    sweep->add_option("--out", out, "Results file (HDF5)")->required();
    sweep->add_option("--threads", threads, "Threads (default: all cores)")->check(CLI::NonNegativeNumber);
    sweep->add_option("--progress", progress, "Progress display on stderr")
        ->check(CLI::IsMember({"auto", "always", "never"}));

    auto* exp = app.add_subcommand("export", "Export the phase-diagram table of a results file");
    exp->add_option("results", results, "Results file (HDF5)")->required()->check(CLI::ExistingFile);
    exp->add_option("--csv", csv, "CSV table to write")->required();
    bool points_table = false;
    exp->add_flag("--points", points_table, "One row per state point (replicas combined) instead of one per job");

    auto* check = app.add_subcommand("check", "Validate a sweep config and count its jobs");
    check->add_option("config", config_file, "Sweep config (JSON)")->required()->check(CLI::ExistingFile);

    vibroshear::BenchOptions bench_options;
    auto* bench = app.add_subcommand("bench", "Time the engine on the default scene (one thread)");
    bench->add_option("--transient", bench_options.transient, "d/V run before timing")->check(CLI::PositiveNumber);
    bench->add_option("--measure", bench_options.measure, "d/V timed")->check(CLI::PositiveNumber);
    bench->add_option("--repeats", bench_options.repeats, "timed pieces (fastest reported as ns_per_particle_step, their mean as ns_per_particle_step_mean)")->check(CLI::PositiveNumber);
    bench->add_option("--particles", bench_options.scene.particles, "N")->check(CLI::PositiveNumber);
    bench->add_option("--pressure", bench_options.scene.pressure, "p/(rho V^2)")->check(CLI::PositiveNumber);
    bench->add_option("--frequency", bench_options.scene.frequency, "f d/V")->check(CLI::NonNegativeNumber);
    bench->add_option("--amplitude", bench_options.scene.amplitude, "A/d")->check(CLI::NonNegativeNumber);
    bench->add_option("--gravity", bench_options.scene.gravity, "g d/V^2")->check(CLI::NonNegativeNumber);
    bench->add_option("--skin", bench_options.scene.skin, "Verlet skin / d")->check(CLI::PositiveNumber);
    bench->add_option("--state", bench_options.state,
                      "Checkpoint of the dense state: read if it exists (no transient), else written");

    CLI11_PARSE(app, argc, argv);
    try {
        if (*sweep) return sweep_command(config_file, out, threads, progress);
        if (*exp) {
            vibroshear::export_csv(results, csv,
                                   points_table ? vibroshear::Table::points : vibroshear::Table::jobs);
            return 0;
        }
        if (*check) return check_command(config_file);
        if (*bench) {
            std::cout << vibroshear::run_bench(bench_options).dump() << std::endl;
            return 0;
        }
    } catch (const std::exception& e) {
        std::cerr << "vibroshear: " << e.what() << "\n";
        return 1;
    }
    return 1;
}
