// The subcommands about what a sweep costs: `vibroshear check` (a config validated, its
// jobs, their cost and the hours they take, the jobs predicted to fail) and `vibroshear
// bench` (the engine timed, whose speed the estimates use).
#include "sweep/cli/commands.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <map>
#include <string>
#include <tuple>
#include <utility>

#include "sweep/cli/cli_support.hpp"
#include "sweep/config/config.hpp"
#include "sweep/plan/adaptive.hpp"
#include "sweep/plan/grid.hpp"
#include "sweep/plan/job_plan.hpp"
#include "sweep/run/bench.hpp"
#include "sweep/run/preflight.hpp"
#include "sweep/run/snapshot.hpp"
#include "sweep/run/sweep.hpp"

namespace vibroshear::cli {

CLI::App* add_check_command(CLI::App& app, CheckArgs& a) {
    auto* check = app.add_subcommand(
        "check", "Validate a sweep config: its jobs, their cost, an estimate of the hours, the jobs predicted to fail");
    check->add_option("config", a.config_file, "Sweep config (JSON)")->required()->check(existing_file());
    check->add_option("--threads", a.threads, "Threads of the estimate (0: all cores)")->check(number_rule(false));
    a.ns_option = check->add_option("--ns-per-particle-step", a.ns_per_particle_step,
                      "Engine speed of the estimate, ns per particle-step of this scene (default: vibroshear bench of the default scene on a 2-core AMD EPYC virtual machine, times the scene's factor: friction x 1.54, size dispersity x 1.92, Hertz x 0.95; time yours with vibroshear bench and the scene's flags)")
        ->check(number_rule(true));
    check->add_flag("--show-config", a.show_config,
                    "Also print the resolved config: every key with its value, defaults filled in (JSON)");
    return check;
}

namespace {

int check_config(const std::string& config_file, int threads, double ns_per_particle_step, bool ns_given,
                 bool show_config) {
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
    if (const std::string note = flow_overlap_note(jobs); !note.empty()) std::cerr << note << "\n";
    for (const auto& k : kick_lines(jobs)) {
        if (k.ends_with("no kick")) std::cerr << "vibroshear: warning: kicked: " << k << "\n";
        else std::cout << "kicked: " << k << "\n";
    }
    // The estimate: the sweep's own schedule (sweep/run/preflight.hpp).
    // The default speed is the default scene's, scaled to this one's (scene_cost_factor); a
    // speed given on the command line is taken as this scene's own.
    const bool default_speed = !ns_given;
    const HoursEstimate estimate = estimate_hours(jobs, threads, ns_per_particle_step, default_speed);
    threads = estimate.threads;
    std::map<double, std::pair<int, double>> by_pressure;  // p -> jobs, particle-steps
    for (const auto& j : jobs) {
        auto& [n, c] = by_pressure[j.scene.pressure];
        ++n;
        c += job_cost(j);
    }
    const double seconds_per_step =
        ns_per_particle_step * (default_speed ? scene_cost_factor(config.scene) : 1.0) * 1e-9;
    const double wall_hours = estimate.wall_hours;
    const std::string scene_note = default_speed ? scene_cost_note(config.scene) : std::string();
    char line[512];
    std::snprintf(line, sizeof line,
                  "estimate: %.3g hours on %d thread%s (%.3g core-hours) at %.3g ns per particle-step%s%s\n",
                  wall_hours, threads, threads == 1 ? "" : "s", cost * seconds_per_step / 3600, ns_per_particle_step,
                  scene_note.c_str(),
                  default_speed
                      ? " (an estimate: vibroshear bench's dense default state on a 2-core AMD EPYC virtual machine; "
                        "time this scene with `vibroshear bench` and its scene flags, and pass --ns-per-particle-step)"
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

int check_command(const CheckArgs& a) {
    return check_config(a.config_file, a.threads, a.ns_per_particle_step, a.ns_option && a.ns_option->count() > 0,
                        a.show_config);
}

CLI::App* add_bench_command(CLI::App& app, BenchArgs& a) {
    auto* bench = app.add_subcommand("bench", "Time the engine on the default scene (one thread, or --threads N systems at once)");
    bench->add_option("--transient", a.options.transient, "d/V run before timing")->check(number_rule(true));
    bench->add_option("--measure", a.options.measure, "d/V timed")->check(number_rule(true));
    bench->add_option("--repeats", a.options.repeats, "timed pieces (fastest reported as ns_per_particle_step, their mean as ns_per_particle_step_mean)")->check(number_rule(true));
    bench->add_option("--particles", a.options.scene.particles, "N")->check(number_rule(true));
    bench->add_option("--pressure", a.options.scene.pressure, "p/(rho V^2)")->check(number_rule(true));
    bench->add_option("--frequency", a.options.scene.frequency, "f d/V")->check(number_rule(false));
    bench->add_option("--amplitude", a.options.scene.amplitude, "A/d")->check(number_rule(false));
    bench->add_option("--gravity", a.options.scene.gravity, "g d/V^2")->check(number_rule(false));
    bench->add_option("--friction", a.options.scene.friction, "mu_p: frictional spheres (their cost)")->check(number_rule(false));
    bench->add_option("--dispersity", a.options.scene.dispersity,
                      "width w of the diameters, uniform in [1 - w/2, 1 + w/2] d (its cost)")
        ->check(CLI::Range(0.0, 1.0));
    bench->add_option("--contact-law", a.law, "normal contact law: linear or hertz (its cost)")
        ->check(CLI::IsMember({"linear", "hertz"}));
    bench->add_option("--skin", a.options.scene.skin, "Verlet skin / d")->check(number_rule(true));
    bench->add_option("--threads", a.options.threads,
                      "N > 1: after the lone system, N independent systems at once, one per thread (parallel_efficiency)")
        ->check(number_rule(true));
    bench->add_flag("--energy", a.options.energy, "keep the energy account while timing (its cost; its balance as energy_balance_error)");
    bench->add_flag("--pair-statistics", a.options.pair_statistics,
                    "also what the pair search works on: the neighbours' gaps, the pairs within a step's reach, and how far spheres "
                    "and pairs move over 1 step and a contact list's life (pair_statistics)");
    bench->add_option("--stiffness", a.stiffness, "k_n/(p d), or auto (default: 1e4)")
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
    bench->add_option("--state", a.options.state,
                      "Checkpoint of the dense state: read if it exists (no transient), else written");
    return bench;
}

int bench_command(BenchArgs& a) {
    if (a.stiffness == "auto") a.options.scene.auto_stiffness = true;
    else if (!a.stiffness.empty()) a.options.scene.stiffness = std::stod(a.stiffness);
    if (a.law == "hertz") a.options.scene.contact_law = vibroshear::ContactLaw::hertz;
    std::cout << vibroshear::run_bench(a.options).dump() << std::endl;
    return 0;
}

}  // namespace vibroshear::cli
