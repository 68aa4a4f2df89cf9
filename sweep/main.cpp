// vibroshear: the command line. The only place where exceptions become exit codes.
//   0  everything asked for was done
//   1  bad input (config, arguments, files): nothing was run
//   2  the sweep ran, but some jobs failed (see the last line and the results file)
//   3  interrupted (signal): the same command resumes
//   4  I/O error (journal or results file not writable, disk full): the sweep stopped
//      cleanly, no job recorded as failed; the same command resumes once it is fixed
#include <unistd.h>

#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <iostream>
#include <map>
#include <tuple>
#include <thread>
#include <algorithm>
#include <functional>

#include <CLI/CLI.hpp>

#include "sweep/bench.hpp"
#include "sweep/config.hpp"
#include "sweep/distributed.hpp"
#include "sweep/export.hpp"
#include "sweep/adaptive.hpp"
#include "sweep/grid.hpp"
#include "sweep/io_error.hpp"
#include "sweep/merge.hpp"
#include "sweep/results_file.hpp"
#include "sweep/rewindow.hpp"
#include "sweep/snapshot.hpp"
#include "sweep/status.hpp"
#include "sweep/sweep.hpp"

#include "vibroshear_version.hpp"  // generated: VIBROSHEAR_VERSION, VIBROSHEAR_GIT_COMMIT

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

// Option checks whose messages say the rule, not a range of 309 digits.
CLI::Validator number_rule(bool strictly_positive) {
    return CLI::Validator(
        [strictly_positive](std::string& text) -> std::string {
            char* end = nullptr;
            const double x = std::strtod(text.c_str(), &end);
            if (text.empty() || end == nullptr || *end != '\0') return "Value " + text + " is not a number";
            if (strictly_positive ? !(x > 0) : !(x >= 0))
                return "Value " + text + (strictly_positive ? " must be > 0" : " must be >= 0");
            return {};
        },
        strictly_positive ? "POSITIVE" : "NONNEGATIVE");
}

int sweep_command(const std::string& config_file, const std::string& out, int threads, const std::string& progress,
                  double progress_interval, const std::string& shard) {
    using namespace vibroshear;
    const SweepConfig config = load_config(config_file);
    SweepOptions options;
    options.threads = threads;
    options.progress = progress == "always" ? ProgressMode::always
                       : progress == "never" ? ProgressMode::never
                                             : ProgressMode::automatic;
    options.progress_interval = progress_interval;
    std::signal(SIGINT, on_signal);
    std::signal(SIGTERM, on_signal);
    // A --shard's share, an MPI run (under mpirun), or the plain sweep: sweep/distributed.hpp.
    const std::optional<SweepReport> ran =
        run_sweep_distributed(config, out, options, shard.empty() ? Shard{} : parse_shard(shard));
    if (!ran) return 0;  // an MPI worker rank: rank 0 reports
    const SweepReport& report = *ran;
    for (const auto& f : report.failures) std::cerr << "vibroshear: failed: " << f << "\n";
    std::cerr << report.summary_line() << "\n";
    if (report.timing.in_jobs > 0) std::cerr << report.timing.line() << "\n";
    if (report.interrupted) return 3;
    return report.failed > 0 ? 2 : 0;
}

// vibroshear merge OUT.h5 SHARD.h5...: 0 every job finished, 2 some failed, 3 some missing
// (the file holds what the shards have, as an interrupted sweep's does).
int merge_command(const std::string& out, const std::vector<std::string>& shards) {
    using namespace vibroshear;
    const MergeReport report = merge_shards(out, std::vector<std::filesystem::path>(shards.begin(), shards.end()));
    for (const auto& w : report.warnings) std::cerr << "vibroshear merge: warning: " << w << "\n";
    const std::size_t shown = std::min<std::size_t>(report.missing.size(), 20);
    for (std::size_t k = 0; k < shown; ++k) std::cerr << "vibroshear merge: missing: " << report.missing[k] << "\n";
    if (report.missing.size() > shown)
        std::cerr << "vibroshear merge: ... and " << report.missing.size() - shown << " more missing\n";
    std::cerr << report.summary_line() << "\n";
    if (!report.missing.empty()) return 3;
    return report.failed > 0 ? 2 : 0;
}

// The estimate's default: ns per flowing particle-step of `vibroshear bench` (dense sheared
// default state, one thread) on this project's 2-core machine (README, "Speed": 20.6-20.9).
constexpr double bench_ns_per_particle_step = 20.0;

int check_command(const std::string& config_file, int threads, double ns_per_particle_step) {
    using namespace vibroshear;
    const SweepConfig config = load_config(config_file);
    const auto jobs = expand_grid(config);
    // The random initial placement, run for every job as the job will run it: a config
    // that check accepts does not fail at placement.
    if (const auto bad = check_placements(jobs); !bad.empty()) {
        throw ConfigError(config_file + ": scene.initial_packing: " + format_g6(config.scene.initial_packing) +
                          " with scene.particles " + std::to_string(config.scene.particles) +
                          ": the random initial placement fails for " + std::to_string(bad.size()) + " of " +
                          std::to_string(jobs.size()) + " jobs (first: " + bad.front().reason +
                          "): lower scene.initial_packing, or use fewer particles or more wall_cells");
    }
    try {
        check_snapshot_times(config, jobs);
    } catch (const ConfigError& e) {
        throw ConfigError(config_file + ": " + e.what());
    }
    double cost = 0, worst = 0;
    for (const auto& j : jobs) cost += job_cost(j), worst += job_cost_max(j);
    std::cout << config_file << ": valid, " << jobs.size() << " jobs, " << cost << " particle-steps\n";
    // One line per state point (replicas counted once): the stiffness and time step it
    // runs with, and its predicted peak overlap against scene.max_overlap.
    // (stiffness: as scene.stiffness counts it, k_n/(p d) or with Hertz (k_h/(p d^(1/2)))^(2/3))
    std::cout << "        p         f         A  stiffness         dt  predicted overlap/d  particle-steps\n";
    int past = 0;
    for (const auto& j : jobs) {
        if (j.replica != 0) continue;
        const Scene scene = make_scene(j.scene);
        const bool warn = scene.predicted_overlap > j.scene.max_overlap * (1 + 1e-9);  // auto lands on the bound
        past += warn ? 1 : 0;
        char line[200];
        std::snprintf(line, sizeof line, "%9.4g %9.4g %9.4g %10.4g %10.4g %20.3g %15.4g%s\n", j.scene.pressure,
                      j.scene.frequency, j.scene.amplitude, stiffness_setting(scene), scene.dt,
                      scene.predicted_overlap, job_cost(j) * config.replicas_of(j.reference),
                      warn ? "  WARNING: past scene.max_overlap" : "");
        std::cout << line;
    }
    if (past > 0)
        std::cerr << "vibroshear: warning: " << past << " state points have a predicted peak overlap past scene.max_overlap ("
                  << config.scene.max_overlap << " d): overlaps of that size are not the rigid-grain limit, and "
                  << "beyond 0.3 d a job fails; set \"stiffness\": \"auto\" to raise k_n where needed\n";
    // The estimate: the jobs in the sweep's order on `threads` slots, each taking cost x ns,
    // each to the first free slot, so the wall time is that schedule's end, not just the
    // sum / threads.
    if (threads <= 0) threads = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
    std::vector<double> costs;
    std::map<double, std::pair<int, double>> by_pressure;  // p -> jobs, particle-steps
    for (const auto& j : jobs) {
        costs.push_back(job_cost(j));
        auto& [n, c] = by_pressure[j.scene.pressure];
        ++n;
        c += costs.back();
    }
    std::vector<std::size_t> order(jobs.size());
    for (std::size_t k = 0; k < order.size(); ++k) order[k] = k;
    sort_in_schedule_order(order, jobs, costs);
    std::vector<double> slot(static_cast<std::size_t>(threads), 0.0);
    for (const std::size_t k : order) *std::min_element(slot.begin(), slot.end()) += costs[k];
    const double seconds_per_step = ns_per_particle_step * 1e-9;
    const double wall_hours = *std::max_element(slot.begin(), slot.end()) * seconds_per_step / 3600;
    char line[300];
    std::snprintf(line, sizeof line,
                  "estimate: %.3g hours on %d threads (%.3g core-hours) at %.3g ns per particle-step%s\n",
                  wall_hours, threads, cost * seconds_per_step / 3600, ns_per_particle_step,
                  ns_per_particle_step == bench_ns_per_particle_step
                      ? " (an estimate: vibroshear bench's dense default state on this project's 2-core machine; "
                        "time yours with `vibroshear bench` and pass --ns-per-particle-step)"
                      : " (an estimate, from --ns-per-particle-step)");
    std::cout << line;
    std::cout << "cost by pressure:\n        p   jobs   particle-steps   share   core-hours\n";
    for (const auto& [p, v] : by_pressure) {
        std::snprintf(line, sizeof line, "%9.4g %6d %16.4g %6.1f %% %12.3g\n", p, v.first, v.second,
                      cost > 0 ? 100 * v.second / cost : 0.0, v.second * seconds_per_step / 3600);
        std::cout << line;
    }
    // Jobs predicted to fail: a predicted peak overlap beyond the failure bound (Scene::max_overlap).
    std::vector<std::string> doomed;
    int doomed_jobs = 0;
    for (const auto& j : jobs) {
        const Scene scene = make_scene(j.scene);
        if (!(scene.predicted_overlap > scene.max_overlap)) continue;
        ++doomed_jobs;
        if (j.replica != 0) continue;
        std::snprintf(line, sizeof line,
                      "p=%g f=%g A=%g: predicted peak overlap %.3g d beyond the failure bound %.3g d (stiffness %.4g; "
                      "raise scene.stiffness or set it to \"auto\")",
                      j.scene.pressure, j.scene.frequency, j.scene.amplitude, scene.predicted_overlap,
                      scene.max_overlap, stiffness_setting(scene));
        doomed.emplace_back(line);
    }
    if (doomed.empty()) {
        std::cout << "jobs predicted to fail: none\n";
    } else {
        std::cout << "jobs predicted to fail: " << doomed_jobs << " (" << doomed.size() << " state points)\n";
        for (const auto& d : doomed) std::cout << "  " << d << "\n";
    }
    if (config.adaptive()) {
        // Adaptive replicas and refinement: the cost lies between every point at
        // run.replicas.min (the first round) and every vibrated point at run.replicas.max,
        // with grid.refine's max_points frequencies added at each (settings, p, A), each
        // costed as the dearest vibrated point there (a refined frequency lies between two).
        double most = 0;
        std::map<std::tuple<PlanGroup, double>, double> dearest;
        for (const auto& j : jobs) {
            if (j.reference) {
                most += job_cost(j);
                continue;
            }
            if (j.replica != 0) continue;
            const double c = job_cost(j);
            most += c * config.replicas_max;
            double& d = dearest[{plan_group(j), j.scene.amplitude}];
            d = std::max(d, c);
        }
        if (config.refine.on())
            for (const auto& [key, c] : dearest) most += c * config.replicas_max * config.refine.max_points;
        std::snprintf(line, sizeof line,
                      "adaptive: %.4g particle-steps (%.3g core-hours) with every point at run.replicas.min (%d); at most "
                      "%.4g (%.3g core-hours) with every vibrated point at run.replicas.max (%d)%s\n",
                      cost, cost * seconds_per_step / 3600, config.replicas, most, most * seconds_per_step / 3600,
                      config.replicas_max,
                      config.refine.on() ? " and grid.refine's max_points frequencies added at each (p, A), each "
                                           "costed as its (p, A)'s dearest point"
                                         : "");
        std::cout << line;
    }
    if (config.run.target_error > 0)  // adaptive production: cost counts the base windows
        std::cout << "adaptive production (run.target_error " << config.run.target_error << "): at most " << worst
                  << " particle-steps if every job runs to run.max_production (" << config.run.max_production
                  << " d/V)\n";
    return 0;
}

}  // namespace

int main(int argc, char** argv) {
    {
        std::string line;
        for (int i = 0; i < argc; ++i) line += (i ? " " : "") + std::string(argv[i]);
        vibroshear::set_provenance_command_line(line);
    }
    CLI::App app{"vibroshear: parameter sweeps of DEM simulations of vibrated granular shear flows"};
    app.require_subcommand(1);
    // Every option's help shows its default ("[auto]", "[0]"); subcommands inherit this.
    app.option_defaults()->always_capture_default();
    app.set_version_flag("--version", std::string(VIBROSHEAR_VERSION) + " (" + VIBROSHEAR_GIT_COMMIT + ")");

    std::string config_file, out, progress = "auto", results, csv, shard;
    int threads = 0;
    auto* sweep = app.add_subcommand("sweep", "Run a sweep, or resume it when FILE.h5 exists");
    sweep->add_option("config", config_file, "Sweep config (JSON)")->required()->check(CLI::ExistingFile);
    sweep->add_option("--out", out, "Results file (HDF5)")->required();
    sweep->add_option("--threads", threads, "Threads (default: all cores)")->check(number_rule(false));
    sweep->add_option("--progress", progress,
                      "Progress on stderr: a live line on a terminal; elsewhere one line per finished job and the "
                      "summary every --progress-interval seconds (never: none)")
        ->check(CLI::IsMember({"auto", "always", "never"}));
    double progress_interval = 300;
    sweep->add_option("--progress-interval", progress_interval,
                      "Seconds between summary lines when stderr is not a terminal")
        ->check(number_rule(true));
    sweep->add_option("--shard", shard,
                      "Run only the I-th of N cost-balanced shares of the jobs (I/N, I from 1 to N) into --out and "
                      "its own journal; join the shards with `vibroshear merge`");

    std::vector<std::string> shard_files;
    auto* merge = app.add_subcommand("merge", "Join the results files of --shard runs into one results file");
    merge->add_option("out", out, "Results file to write (HDF5), with its journal")->required();
    merge->add_option("shards", shard_files, "The shards' results files (each next to its .journal)")->required();

    std::string rewindow_source;
    vibroshear::RewindowOptions rewindow_options;
    auto* rewindow = app.add_subcommand(
        "rewindow", "A finished sweep's results over a shorter window of each run (after a longer transient), "
                    "from the samples its journal keeps: nothing is run");
    rewindow->add_option("results", rewindow_source, "Results file of the sweep (next to its .journal)")
        ->required()->check(CLI::ExistingFile);
    rewindow->add_option("--window", rewindow_options.window, "the new production window, d/V (whole periods)")
        ->required()->check(number_rule(true));
    rewindow->add_option("--skip", rewindow_options.skip,
                         "d/V of each job's window added to its transient (whole samples; default 0)")
        ->check(number_rule(false));
    rewindow->add_option("--out", out, "Results file to write (HDF5; must not exist)")->required();

    auto* exp = app.add_subcommand("export", "Export the phase-diagram table of a results file");
    exp->add_option("results", results, "Results file (HDF5)")->required()->check(CLI::ExistingFile);
    exp->add_option("--csv", csv, "CSV table to write")->required();
    bool points_table = false;
    bool boundaries_table = false;
    exp->add_flag("--points", points_table, "One row per state point (replicas combined) instead of one per job");
    exp->add_flag("--boundaries", boundaries_table,
                  "One row per (p, A) and phase boundary: its bracket in u and status (/boundaries)")
        ->excludes("--points");

    auto* check = app.add_subcommand(
        "check", "Validate a sweep config: its jobs, their cost, an estimate of the hours, the jobs predicted to fail");
    check->add_option("config", config_file, "Sweep config (JSON)")->required()->check(CLI::ExistingFile);
    int check_threads = 0;
    double ns_per_particle_step = bench_ns_per_particle_step;
    check->add_option("--threads", check_threads, "Threads of the estimate (0: all cores)")->check(number_rule(false));
    check->add_option("--ns-per-particle-step", ns_per_particle_step,
                      "Engine speed of the estimate (default: the bench on this project's machine)")
        ->check(number_rule(true));

    vibroshear::BenchOptions bench_options;
    auto* bench = app.add_subcommand("bench", "Time the engine on the default scene (one thread, or --threads N systems at once)");
    bench->add_option("--transient", bench_options.transient, "d/V run before timing")->check(number_rule(true));
    bench->add_option("--measure", bench_options.measure, "d/V timed")->check(number_rule(true));
    bench->add_option("--repeats", bench_options.repeats, "timed pieces (fastest reported as ns_per_particle_step, their mean as ns_per_particle_step_mean)")->check(number_rule(true));
    bench->add_option("--particles", bench_options.scene.particles, "N")->check(number_rule(true));
    bench->add_option("--pressure", bench_options.scene.pressure, "p/(rho V^2)")->check(number_rule(true));
    bench->add_option("--frequency", bench_options.scene.frequency, "f d/V")->check(number_rule(false));
    bench->add_option("--amplitude", bench_options.scene.amplitude, "A/d")->check(number_rule(false));
    bench->add_option("--gravity", bench_options.scene.gravity, "g d/V^2")->check(number_rule(false));
    bench->add_option("--friction", bench_options.scene.friction, "mu_p: frictional spheres (their cost)")->check(number_rule(false));
    bench->add_option("--dispersity", bench_options.scene.dispersity,
                      "width w of the diameters, uniform in [1 - w/2, 1 + w/2] d (its cost)")
        ->check(CLI::Range(0.0, 1.0));
    std::string bench_law = "linear";
    bench->add_option("--contact-law", bench_law, "normal contact law: linear or hertz (its cost)")
        ->check(CLI::IsMember({"linear", "hertz"}));
    bench->add_option("--skin", bench_options.scene.skin, "Verlet skin / d")->check(number_rule(true));
    bench->add_option("--threads", bench_options.threads,
                      "N > 1: after the lone system, N independent systems at once, one per thread (parallel_efficiency)")
        ->check(number_rule(true));
    bench->add_flag("--energy", bench_options.energy, "keep the energy account while timing (its cost; its balance as energy_balance_error)");
    bench->add_flag("--pair-statistics", bench_options.pair_statistics,
                    "also what the pair search works on: the neighbours' gaps, the pairs within a step's reach, and how far spheres "
                    "and pairs move over 1 step and a contact list's life (pair_statistics)");
    std::string bench_stiffness;
    bench->add_option("--stiffness", bench_stiffness, "k_n/(p d), or auto (default: 1e4)")
        ->check([](const std::string& v) -> std::string {
            if (v == "auto") return "";
            try {
                std::size_t used = 0;
                const double x = std::stod(v, &used);
                if (used == v.size() && x > 0 && std::isfinite(x)) return "";
            } catch (const std::exception&) {
            }
            return "Value " + v + " is neither a stiffness > 0 nor auto";
        });
    bench->add_option("--state", bench_options.state,
                      "Checkpoint of the dense state: read if it exists (no transient), else written");

    std::string status_of;
    auto* status = app.add_subcommand(
        "status", "Say what a sweep has done: jobs finished, failed, running, interrupted and left (from its journal; "
                  "safe while the sweep runs)");
    status->add_option("results", status_of, "Results file of the sweep (OUT.h5) or its journal (OUT.h5.journal)")
        ->required();

    auto* help = app.add_subcommand("help", "Print this help");

    try {
        app.parse(argc, argv);
    } catch (const CLI::CallForHelp& e) {
        return app.exit(e);
    } catch (const CLI::CallForAllHelp& e) {
        return app.exit(e);
    } catch (const CLI::CallForVersion& e) {
        return app.exit(e);
    } catch (const CLI::ParseError& e) {
        // Exit 1 for every command-line mistake (README: "1 bad input"), with CLI11's message.
        if (app.get_subcommands().empty()) {
            if (argc < 2) {
                std::cerr << app.help() << "\nvibroshear: a command is required: sweep, status, merge, rewindow, check, export, bench or help\n";
            } else {
                const std::string first = argv[1];
                if (!first.empty() && first[0] != '-')
                    std::cerr << "vibroshear: unknown command \"" << first
                              << "\" (commands: sweep, status, merge, rewindow, check, export, bench, help)\nRun 'vibroshear --help' for more information.\n";
                else
                    app.exit(e);
            }
        } else {
            app.exit(e);
        }
        return 1;
    }
    try {
        if (*help) {  // the whole program's help, every command's options with their defaults
            std::cout << app.get_formatter()->make_help(&app, argv[0], CLI::AppFormatMode::All);
            return 0;
        }
        if (*sweep) return sweep_command(config_file, out, threads, progress, progress_interval, shard);
        if (*merge) return merge_command(out, shard_files);
        if (*rewindow) {
            try {
                std::cout << vibroshear::rewindow(rewindow_source, out, rewindow_options).summary_line() << std::endl;
            } catch (const vibroshear::IoError& e) {
                std::cerr << "vibroshear: I/O error: " << e.what() << "\nvibroshear: " << out
                          << " was not written; the source is untouched\n";
                return 4;
            }
            return 0;
        }
        if (*exp) {
            vibroshear::export_csv(results, csv,
                                   points_table       ? vibroshear::Table::points
                                   : boundaries_table ? vibroshear::Table::boundaries
                                                      : vibroshear::Table::jobs);
            return 0;
        }
        if (*check) return check_command(config_file, check_threads, ns_per_particle_step);
        if (*status) {
            std::cout << vibroshear::sweep_status(status_of).text();
            return 0;
        }
        if (*bench) {
            if (bench_stiffness == "auto") bench_options.scene.auto_stiffness = true;
            else if (!bench_stiffness.empty()) bench_options.scene.stiffness = std::stod(bench_stiffness);
            if (bench_law == "hertz") bench_options.scene.contact_law = vibroshear::ContactLaw::hertz;
            std::cout << vibroshear::run_bench(bench_options).dump() << std::endl;
            return 0;
        }
    } catch (const vibroshear::IoError& e) {
        std::cerr << "vibroshear: I/O error: " << e.what()
                  << "\nvibroshear: the sweep stopped; no job was recorded as a failure and every finished job "
                     "recorded is kept: fix the cause and run the same command again to resume\n";
        return 4;
    } catch (const std::exception& e) {
        std::cerr << "vibroshear: " << e.what() << "\n";
        return 1;
    }
    return 1;
}
