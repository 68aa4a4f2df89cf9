// vibroshear: the command line. The only place where exceptions become exit codes
// (exit_statuses below, also in --help):
//   0  everything asked for was done
//   1  bad input (config, arguments, files; an output path that is a directory, in a
//      folder that does not exist or cannot be written): nothing was run or written
//   2  sweep, merge: some jobs failed (see the last line and the results file)
//   3  sweep: interrupted (signal), the same command resumes; merge: some jobs missing
//   4  I/O error while writing (disk full, the journal not writable): the sweep stopped
//      cleanly, no job recorded as failed, the same command resumes once it is fixed;
//      other commands: their output was not written, their inputs are untouched
#include <fcntl.h>
#include <unistd.h>

#include <cerrno>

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

#include "sweep/cluster/distributed.hpp"
#include "sweep/cluster/merge.hpp"
#include "sweep/config/config.hpp"
#include "sweep/io/export.hpp"
#include "sweep/io/io_error.hpp"
#include "sweep/io/results_file.hpp"
#include "sweep/plan/adaptive.hpp"
#include "sweep/plan/grid.hpp"
#include "sweep/run/bench.hpp"
#include "sweep/run/journal.hpp"
#include "sweep/run/preflight.hpp"
#include "sweep/run/rewindow.hpp"
#include "sweep/run/snapshot.hpp"
#include "sweep/run/status.hpp"
#include "sweep/run/sweep.hpp"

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

// An input file that must exist: "nope.json does not exist" (CLI11 prefixes the argument's name).
CLI::Validator existing_file() {
    return CLI::Validator(
        [](std::string& text) -> std::string {
            std::error_code ec;
            const auto st = std::filesystem::status(text, ec);
            if (!std::filesystem::exists(st)) return text + " does not exist";
            if (std::filesystem::is_directory(st)) return text + " is a directory, not a file";
            return {};
        },
        "FILE");
}

const char* const exit_statuses =
    "Exit status: 0 done; 1 bad input (config, command line, a file that does not exist, an output path that is a "
    "directory, in a folder that does not exist or cannot be written): nothing was run or written; 2 sweep, merge: "
    "some jobs failed; 3 sweep: interrupted (the same command resumes), merge: some jobs missing; 4 I/O error while "
    "writing (disk full, the journal not writable): the sweep stops cleanly and the same command resumes once it is "
    "fixed; other commands write nothing and leave their inputs as they are.";

// The name of `names` nearest to `word`, when near enough to be a typo of it; else empty.
std::string nearest(const std::string& word, const std::vector<std::string>& names) {
    std::string best;
    std::size_t best_d = SIZE_MAX;
    for (const auto& n : names)
        if (const std::size_t d = vibroshear::edit_distance(word, n); d < best_d) best_d = d, best = n;
    const bool prefix = !best.empty() && word.size() >= 3 && best.rfind(word, 0) == 0;  // --thr for --threads
    return best_d <= std::max<std::size_t>(2, best.size() / 3) || prefix ? best : std::string();
}

std::string joined(const std::vector<std::string>& names, const std::string& sep = ", ") {
    std::string text;
    for (const auto& n : names) text += (text.empty() ? "" : sep) + n;
    return text;
}

std::vector<std::string> command_names(const CLI::App& app) {
    std::vector<std::string> names;
    for (const CLI::App* sub : app.get_subcommands([](const CLI::App*) { return true; })) names.push_back(sub->get_name());
    return names;
}

// A subcommand's option names as typed: "--threads", "-h".
std::vector<std::string> option_names(const CLI::App& app) {
    std::vector<std::string> names;
    for (const CLI::Option* o : app.get_options()) {
        for (const auto& l : o->get_lnames()) names.push_back("--" + l);
        for (const auto& s : o->get_snames()) names.push_back("-" + s);
    }
    return names;
}

// A command-line mistake: exit 1, every line prefixed, with a did-you-mean for a mistyped
// option or command.
int command_line_error(CLI::App& app, const CLI::ParseError& e, int argc, char** argv) {
    const std::vector<std::string> commands = command_names(app);
    const std::vector<CLI::App*> parsed = app.get_subcommands();
    if (parsed.empty() && argc < 2) {
        std::cerr << app.help() << "\nvibroshear: a command is required: " << joined(commands) << "\n";
        return 1;
    }
    if (parsed.empty() && argv[1][0] != '-') {
        const std::string first = argv[1];
        const std::string near = nearest(first, commands);
        std::cerr << "vibroshear: unknown command \"" << first << "\""
                  << (near.empty() ? "" : " (did you mean \"" + near + "\"?)") << " (commands: " << joined(commands)
                  << ")\nvibroshear: run 'vibroshear help' for more information\n";
        return 1;
    }
    CLI::App& where = parsed.empty() ? app : *parsed.front();
    const std::string prefix = parsed.empty() ? "vibroshear: " : "vibroshear: " + where.get_name() + ": ";
    // The options given that the command does not know, in the order given (before the
    // mistake CLI11 names first, often "config is required" for "check --bogus").
    const std::vector<std::string> names = option_names(where);
    std::vector<std::string> unknown;
    for (int k = parsed.empty() ? 1 : 2; k < argc; ++k) {
        const std::string a = argv[k];
        if (a == "--") break;
        if (a.size() < 2 || a[0] != '-') continue;
        char* end = nullptr;
        std::strtod(a.c_str(), &end);
        if (end != nullptr && *end == '\0') continue;  // a negative number: an option's value
        const std::string name = a.rfind("--", 0) == 0 ? a.substr(0, a.find('=')) : a.substr(0, 2);
        if (std::find(names.begin(), names.end(), name) == names.end() &&
            std::find(unknown.begin(), unknown.end(), name) == unknown.end())
            unknown.push_back(name);
    }
    if (unknown.empty()) {
        std::cerr << prefix << e.what() << "\n";
    } else {
        for (const std::string& name : unknown) {
            const std::string near = nearest(name, names);
            std::cerr << prefix << "unknown option " << name
                      << (near.empty() ? " (options: " + joined(names) + ")" : " (did you mean " + near + "?)") << "\n";
        }
    }
    std::cerr << "vibroshear: run 'vibroshear help" << (parsed.empty() ? "" : " " + where.get_name())
              << "' for " << (parsed.empty() ? "the commands" : "its options") << "\n";
    return 1;
}

// An output path refused before anything runs (exit 1): a directory, in a folder that does
// not exist, is not a folder or cannot be written (a file created and removed there: root
// passes every permission check, a read-only file system does not).
void check_output_path(const std::string& flag, const std::filesystem::path& path) {
    namespace fs = std::filesystem;
    std::error_code ec;
    if (path.empty()) throw std::invalid_argument(flag + ": the file name is empty");
    if (fs::is_directory(path, ec))
        throw std::invalid_argument(flag + " " + path.string() + " is a directory: give a file's name");
    const fs::path parent = path.parent_path().empty() ? fs::path(".") : path.parent_path();
    if (!fs::exists(parent, ec))
        throw std::invalid_argument(flag + " " + path.string() + ": its folder " + parent.string() +
                                    " does not exist (create it first)");
    if (!fs::is_directory(parent, ec))
        throw std::invalid_argument(flag + " " + path.string() + ": " + parent.string() + " is not a folder");
    const fs::path probe = parent / (path.filename().string() + ".probe." + std::to_string(::getpid()) + ".tmp");
    const int fd = ::open(probe.c_str(), O_WRONLY | O_CREAT | O_EXCL, 0644);
    if (fd < 0)
        throw std::invalid_argument(flag + " " + path.string() + ": cannot create files in its folder " +
                                    parent.string() + ": " + std::strerror(errno));
    ::close(fd);
    ::unlink(probe.c_str());
}

int sweep_command(const std::string& config_file, const std::string& out, int threads, const std::string& progress,
                  double progress_interval, const std::string& shard, bool verbose) {
    using namespace vibroshear;
    const SweepConfig config = load_config(config_file);
    for (const auto& w : duplicate_grid_values(config)) std::cerr << "vibroshear: warning: " << w << "\n";
    check_results_path(out);  // "--out X is a directory", ...
    check_output_path("--out", out);
    SweepOptions options;
    options.threads = threads;
    options.progress = progress == "always" ? ProgressMode::always
                       : progress == "never" ? ProgressMode::never
                                             : ProgressMode::automatic;
    options.progress_interval = progress_interval;
    std::signal(SIGINT, on_signal);
    std::signal(SIGTERM, on_signal);
    // A --shard's share, an MPI run (under mpirun), or the plain sweep: sweep/cluster/distributed.hpp.
    const std::optional<SweepReport> ran =
        run_sweep_distributed(config, out, options, shard.empty() ? Shard{} : parse_shard(shard));
    if (!ran) return 0;  // an MPI worker rank: rank 0 reports
    const SweepReport& report = *ran;
    for (const auto& f : report.failures) std::cerr << "vibroshear: failed: " << f << "\n";
    std::cerr << report.summary_line() << "\n";
    if (verbose && report.timing.in_jobs > 0) std::cerr << report.timing.line() << "\n";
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

int check_command(const std::string& config_file, int threads, double ns_per_particle_step, bool show_config) {
    using namespace vibroshear;
    const SweepConfig config = load_config(config_file);
    for (const auto& w : duplicate_grid_values(config)) std::cerr << "vibroshear: warning: " << w << "\n";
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
        const bool warn = overlap_past_bound(j);
        past += warn ? 1 : 0;
        char line[200];
        std::snprintf(line, sizeof line, "%9.4g %9.4g %9.4g %10.4g %10.4g %20.3g %15.4g%s\n", j.scene.pressure,
                      j.scene.frequency, j.scene.amplitude, stiffness_setting(scene), scene.dt,
                      scene.predicted_overlap, job_cost(j) * config.replicas_of(j.reference),
                      warn ? "  WARNING: past scene.max_overlap" : "");
        std::cout << line;
    }
    if (past > 0)
        std::cerr << overlap_warning(past, past == 1 ? "state point" : "state points", config.scene.max_overlap) << "\n";
    // The estimate: the sweep's own schedule (sweep/run/preflight.hpp).
    const HoursEstimate estimate = estimate_hours(jobs, threads, ns_per_particle_step);
    threads = estimate.threads;
    std::map<double, std::pair<int, double>> by_pressure;  // p -> jobs, particle-steps
    for (const auto& j : jobs) {
        auto& [n, c] = by_pressure[j.scene.pressure];
        ++n;
        c += job_cost(j);
    }
    const double seconds_per_step = ns_per_particle_step * 1e-9;
    const double wall_hours = estimate.wall_hours;
    char line[300];
    std::snprintf(line, sizeof line,
                  "estimate: %.3g hours on %d threads (%.3g core-hours) at %.3g ns per particle-step%s\n",
                  wall_hours, threads, cost * seconds_per_step / 3600, ns_per_particle_step,
                  ns_per_particle_step == bench_ns_per_particle_step
                      ? " (an estimate: vibroshear bench's dense default state on a 2-core AMD EPYC virtual machine; "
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
    const FailureForecast doomed = forecast_failures(jobs);
    if (doomed.points.empty()) {
        std::cout << "jobs predicted to fail: none\n";
    } else {
        std::cout << "jobs predicted to fail: " << doomed.jobs << " (" << doomed.points.size() << " state points)\n";
        for (const auto& d : doomed.points) std::cout << "  " << d << "\n";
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
    if (show_config)
        std::cout << "resolved config (every default filled in: what the sweep runs):\n" << config.resolved.dump(2) << "\n";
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
    app.footer(exit_statuses);

    std::string config_file, out, progress = "auto", results, csv, shard;
    int threads = 0;
    auto* sweep = app.add_subcommand("sweep", "Run a sweep, or resume it when FILE.h5 exists");
    sweep->add_option("config", config_file, "Sweep config (JSON)")->required()->check(existing_file());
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
    bool verbose = false;
    sweep->add_flag("--verbose", verbose,
                    "At the end, also where this run's time went: the engine, checkpoints, the jobs' rest, outside "
                    "the jobs (docs/performance.md)");
    sweep->footer("Exit status: 0 every job finished; 1 bad input (config, command line, --out a directory, in a "
                  "folder that does not exist or cannot be written): nothing run; 2 some jobs failed; 3 interrupted "
                  "(run the same command again to resume); 4 I/O error (disk full, the journal not writable): the "
                  "sweep stopped cleanly, no job recorded as failed; the same command resumes once it is fixed.");

    std::vector<std::string> shard_files;
    auto* merge = app.add_subcommand("merge", "Join the results files of --shard runs into one results file");
    merge->add_option("out", out, "Results file to write (HDF5), with its journal")->required();
    merge->add_option("shards", shard_files, "The shards' results files (each next to its .journal)")->required();
    merge->footer("Exit status: 0 every job finished; 1 bad input (nothing written); 2 some jobs failed; 3 some jobs "
                  "missing (the file holds what the shards have); 4 I/O error while writing OUT (the shards are only "
                  "read: fix the cause and run the same command again).");

    std::string rewindow_source;
    vibroshear::RewindowOptions rewindow_options;
    auto* rewindow = app.add_subcommand(
        "rewindow", "A finished sweep's results over a shorter window of each run (after a longer transient), "
                    "from the samples its journal keeps: nothing is run");
    rewindow->add_option("results", rewindow_source, "Results file of the sweep (next to its .journal)")
        ->required()->check(existing_file());
    rewindow->add_option("--window", rewindow_options.window, "the new production window, d/V (whole periods)")
        ->required()->check(number_rule(true));
    rewindow->add_option("--skip", rewindow_options.skip,
                         "d/V of each job's window added to its transient (whole samples; default 0)")
        ->check(number_rule(false));
    rewindow->add_option("--out", out, "Results file to write (HDF5; must not exist)")->required();

    auto* exp = app.add_subcommand("export", "Export the phase-diagram table of a results file");
    exp->add_option("results", results, "Results file (HDF5)")->required()->check(existing_file());
    exp->add_option("--csv", csv, "CSV table to write (and its sidecar CSV.json); - for standard output")->required();
    bool points_table = false;
    bool boundaries_table = false;
    exp->add_flag("--points", points_table, "One row per state point (replicas combined) instead of one per job");
    exp->add_flag("--boundaries", boundaries_table,
                  "One row per (p, A) and phase boundary: its bracket in u and status (/boundaries)")
        ->excludes("--points");

    auto* check = app.add_subcommand(
        "check", "Validate a sweep config: its jobs, their cost, an estimate of the hours, the jobs predicted to fail");
    check->add_option("config", config_file, "Sweep config (JSON)")->required()->check(existing_file());
    int check_threads = 0;
    double ns_per_particle_step = vibroshear::bench_ns_per_particle_step;
    check->add_option("--threads", check_threads, "Threads of the estimate (0: all cores)")->check(number_rule(false));
    check->add_option("--ns-per-particle-step", ns_per_particle_step,
                      "Engine speed of the estimate, ns per particle-step (default: vibroshear bench on a 2-core AMD EPYC virtual machine; time yours with vibroshear bench)")
        ->check(number_rule(true));
    bool show_config = false;
    check->add_flag("--show-config", show_config,
                    "Also print the resolved config: every key with its value, defaults filled in (JSON)");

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

    auto* help = app.add_subcommand("help", "Print this help, or a command's (help COMMAND)");
    std::string help_topic;
    help->add_option("command", help_topic, "The command whose options to print");
    for (CLI::App* sub : {exp, rewindow, check, bench, status, help})
        sub->footer("Exit status: 0 done; 1 bad input (nothing written); 4 I/O error while writing (nothing "
                    "written, the inputs untouched).");

    try {
        app.parse(argc, argv);
    } catch (const CLI::CallForHelp& e) {
        return app.exit(e);
    } catch (const CLI::CallForAllHelp& e) {
        return app.exit(e);
    } catch (const CLI::CallForVersion& e) {
        return app.exit(e);
    } catch (const CLI::ParseError& e) {
        // Exit 1 for every command-line mistake (README: "1 bad input").
        return command_line_error(app, e, argc, argv);
    }
    // What an I/O error stopped (exit 4), by command: only a sweep resumes.
    const auto io_failure = [&](const vibroshear::IoError& e) {
        const std::string what = e.what();
        if (*sweep)
            std::cerr << "vibroshear: I/O error: " << what
                      << "\nvibroshear: the sweep stopped; no job was recorded as a failure and every finished job "
                         "recorded is kept: fix the cause and run the same command again to resume\n";
        else if (*merge)
            std::cerr << "vibroshear: merge: I/O error: " << what << "\nvibroshear: merge: " << out
                      << " is not complete; the shards are untouched: fix the cause and run the same command again\n";
        else if (*rewindow)
            std::cerr << "vibroshear: rewindow: I/O error: " << what << "\nvibroshear: rewindow: " << out
                      << " was not written; the source is untouched\n";
        else if (*exp)
            std::cerr << "vibroshear: export: cannot write the table: " << what
                      << "\nvibroshear: export: the results file is untouched: fix the cause and run the same command "
                         "again\n";
        else
            std::cerr << "vibroshear: " << (app.get_subcommands().empty() ? "" : app.get_subcommands().front()->get_name() + ": ")
                      << "I/O error: " << what << "\n";
        return 4;
    };
    try {
        if (*help) {
            if (help_topic.empty()) {  // the whole program's help, every command's options with their defaults
                std::cout << app.get_formatter()->make_help(&app, argv[0], CLI::AppFormatMode::All);
                return 0;
            }
            for (CLI::App* sub : app.get_subcommands([](const CLI::App*) { return true; }))
                if (sub->get_name() == help_topic) {
                    std::cout << sub->help(argv[0]);
                    return 0;
                }
            const std::vector<std::string> commands = command_names(app);
            const std::string near = nearest(help_topic, commands);
            std::cerr << "vibroshear: help: unknown command \"" << help_topic << "\""
                      << (near.empty() ? "" : " (did you mean \"" + near + "\"?)") << " (commands: " << joined(commands)
                      << ")\n";
            return 1;
        }
        if (*sweep) return sweep_command(config_file, out, threads, progress, progress_interval, shard, verbose);
        if (*merge) {
            check_output_path("merge: OUT", out);
            return merge_command(out, shard_files);
        }
        if (*rewindow) {
            check_output_path("rewindow: --out", out);
            std::cout << vibroshear::rewindow(rewindow_source, out, rewindow_options).summary_line() << std::endl;
            return 0;
        }
        if (*exp) {
            if (csv != "-") check_output_path("export: --csv", csv);
            vibroshear::export_csv(results, csv,
                                   points_table       ? vibroshear::Table::points
                                   : boundaries_table ? vibroshear::Table::boundaries
                                                      : vibroshear::Table::jobs);
            return 0;
        }
        if (*check) return check_command(config_file, check_threads, ns_per_particle_step, show_config);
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
        return io_failure(e);
    } catch (const std::exception& e) {
        // sweep's and check's messages name the config file; the others' their command.
        const std::string what = e.what();
        std::string command = app.get_subcommands().empty() ? "" : app.get_subcommands().front()->get_name();
        if (command == "sweep" || command == "check" || what.rfind(command + ":", 0) == 0) command.clear();
        std::cerr << "vibroshear: " << (command.empty() ? "" : command + ": ") << what << "\n";
        return 1;
    }
    return 1;
}
