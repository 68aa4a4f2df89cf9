// The sweep configuration (its keys: results_schema/config.schema.json, docs/usage.md): JSON parsed once, at the edge, into
// typed structs. Nothing past this file sees a JSON key.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

#include "engine/scene.hpp"
#include "sweep/config/job.hpp"

namespace vibroshear {

// One axis of the grid: a list, {"linspace": [a, b, n]} or {"logspace": [a, b, n]}
// (a and b the end values themselves, not their logarithms).
struct Axis {
    enum class Kind { list, linspace, logspace };
    Kind kind = Kind::list;
    std::vector<double> values;  // the expanded values, in the order given
};

struct BootstrapParams {
    int resamples = 1000;     // B
    double confidence = 0.95;  // of the reported interval
    // A vibrated run's errors of mean mu and H from batch means over whole vibration
    // periods (period_batch_mean, sweep/stats/statistics.hpp) where its window holds enough of
    // them; false: the stationary bootstrap for every run.
    bool period_batches = true;
};

// How jobs are classified (docs/model.md §3). A job is superlubric when mu < superlubric_mu;
// weakening when mu/mu0 < weakening_ratio and mu0 - mu > weakening_sigmas * (combined error);
// otherwise no weakening.
struct PhaseRule {
    double superlubric_mu = 0.01;
    double weakening_ratio = 0.9;
    double weakening_sigmas = 2.0;
};

struct AnalysisParams {
    double efficiency = 1.0;        // eta of eq. 1
    PhaseRule phase;
    // Two branches (docs/model.md §3): a point's replicas are on two branches when their
    // H_bar, sorted, have a gap wider than bistable_gap times the lower side's mean and
    // than bistable_sigmas combined errors of the two runs beside it.
    double bistable_gap = 0.25;
    double bistable_sigmas = 4.0;
    double drift_sigmas = 3.0;      // a trend over the window larger than this many errors flags drift
    double fit_gamma_min = 0.2;     // mu = c/u is fitted over jobs with Gamma above this
};

// Output options (docs/model.md §8: nothing written unless asked).
struct OutputParams {
    bool time_series = true;            // per-job time series in the results file
    std::vector<double> snapshot_times;  // d/V from the start of production; empty: none
    bool energy = false;                 // the energy account of each job's window (/jobs energy_*)
};

// Phase boundaries a refinement brackets (grid.refine): weakening, between no weakening
// and weakening (or superlubric); superlubric, between a mu above and below
// analysis.superlubric_mu.
enum class Boundary : int { weakening = 0, superlubric = 1 };
std::string_view boundary_name(Boundary b);

// grid.refine: frequencies added at each (settings, p, A), in log u between neighbours on
// either side of a boundary, until it is bracketed within `ratio` in u or `max_points`
// frequencies were added there (sweep/plan/adaptive.hpp).
struct RefineParams {
    std::vector<Boundary> boundaries;  // empty: no refinement
    double ratio = 1.2;                // u_high / u_low of a bracket
    int max_points = 8;                // frequencies added per (settings, p, A), all boundaries together
    bool on() const { return !boundaries.empty(); }
};

// Numerical settings given as sweep axes (scene.particles, scene.stiffness,
// scene.dt_fraction, run.production: each a list, linspace or logspace instead of a
// number), for studies of accuracy against cost. An empty axis: the setting is the
// scene's or run's single value.
struct SettingAxes {
    Axis particles, stiffness, dt_fraction, production;
    bool any() const {
        return !particles.values.empty() || !stiffness.values.empty() || !dt_fraction.values.empty() ||
               !production.values.empty();
    }
};

// One combination of the settings, as a job runs it. With a particles axis, the walls
// (scene.wall_cells) are those of the axis's largest N, and a smaller N gets walls scaled
// by s = (N / N_max)^(1/3) (nx = round(nx s) at least 4, ny = the even number nearest
// ny s, at least 6), so the layer keeps its aspect H/Lx.
struct Settings {
    int particles = 0, wall_nx = 0, wall_ny = 0;
    double stiffness = 0, dt_fraction = 0, production = 0;
};

struct SweepConfig {
    SceneParams scene;     // scene defaults; pressure, frequency, amplitude, seed are set per job
    RunParams run;
    Axis pressure, frequency, amplitude;
    std::uint64_t seed = 1;
    int replicas = 1;      // run.replicas: independent runs (seeds, placements) per state point
    // run.replicas as {"min": replicas, "max": replicas_max}: points whose phase is
    // undetermined get more replicas in rounds, up to replicas_max (sweep/plan/adaptive.hpp).
    // replicas_max == replicas: a fixed count.
    int replicas_max = 1;
    // run.reference_replicas: those of each f = 0 reference point (at least run.replicas; its
    // default). mu0 divides every mu/mu0 and enters the phases and eps, and the dense
    // reference's seeds scatter more than one run's bootstrap error says (docs/model.md §4),
    // while it is the cheapest job of its pressure.
    int reference_replicas = 1;
    int replicas_of(bool reference) const { return reference ? reference_replicas : replicas; }
    RefineParams refine;   // grid.refine (off: no frequencies are added)
    double gamma_min = 0;  // grid.gamma_min: vibrated points with Gamma below it are not run (0: all run)
    double u_max = 0;      // grid.u_max: vibrated points with u = 2 pi f A above it are not run (0: all run)
    // True when the jobs depend on finished results (adaptive replicas or refinement).
    bool adaptive() const { return replicas_max > replicas || refine.on(); }
    SettingAxes settings;  // numerical settings given as axes (empty: none)
    BootstrapParams bootstrap;
    AnalysisParams analysis;
    OutputParams output;
    nlohmann::json resolved;  // the whole config with every default filled in (canonical)
};

// scene.overlap_margin's default with "stiffness": "auto" (a calibrated overlap model): of
// the study's lone-run grid and adaptive run, 92.6 % of the jobs' measured peaks lie below
// 1.5 times calibrated_flow's prediction (docs/model.md §10).
inline constexpr double default_overlap_margin = 1.5;

// Optimal string alignment distance between two words (insertions, deletions,
// substitutions and transpositions of neighbours each cost 1): the did-you-mean of the
// config's keys and of the command line's options.
std::size_t edit_distance(std::string_view a, std::string_view b);

// A number in a message, to six significant digits ("%.6g").
std::string format_g6(double x);

// Thrown for any invalid config; what() names the key path and the value,
// e.g. "scene.restitution: 1.5 is outside (0, 1]".
struct ConfigError : std::runtime_error {
    using std::runtime_error::runtime_error;
};

SweepConfig parse_config(const nlohmann::json& j);

// Every combination of the setting axes, in the order particles, stiffness, dt_fraction,
// production (the last varying fastest); one combination (the scene's own values) when
// there are no setting axes.
std::vector<Settings> setting_combinations(const SweepConfig& c);
// The scene and run of a combination.
void apply_settings(const Settings& settings, SceneParams& scene, RunParams& run);
SweepConfig load_config(const std::filesystem::path& file);  // adds the file name to errors

// The config as JSON with every default filled in; parse_config(to_json(c)) == c.
nlohmann::json to_json(const SweepConfig& c);

// Human-readable list of what differs between two resolved configs, one line per
// changed key: "grid.pressure: [1, 10] -> [1, 10, 100]". Empty when equal.
std::vector<std::string> describe_changes(const nlohmann::json& before, const nlohmann::json& after);

}  // namespace vibroshear
