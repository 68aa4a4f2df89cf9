// The whole scene at every state point of the grid, and at every combination of the
// setting axes, checked before anything runs: the engine's own checks (make_scene), the
// time step, the thinnest layer and the step counts of the run lengths.
#include "sweep/config/parse.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

namespace vibroshear::config_parsing {

namespace {

// Bounds on a scene's time step and a job's step counts (every count must fit in int64
// with room to spare, and a job beyond 1e15 steps would not end anyway).
constexpr double max_steps = 1e15;        // time steps of any run length
constexpr double max_dt = 0.1;            // d/V: a sphere at the shear speed moves 0.1 d in a step
constexpr double max_steps_per_time = 1e12;  // steps per d/V (dt >= 1e-12 d/V)
// The thinnest layer accepted: N spheres at random close packing (0.64) over the box
// must be at least this many diameters thick (a layer to shear, not a few loose spheres).
constexpr double min_layer = 2.0;

// The key to blame for a time step out of bounds, by which of stiffness, pressure and
// dt_fraction is furthest from the default scene in the direction that moved dt (dt goes
// as dt_fraction / sqrt(stiffness p)).
std::string dt_culprit(const SceneParams& s, bool too_long) {
    const SceneParams d;
    const double k = s.auto_stiffness ? d.stiffness : s.stiffness;
    const double r_k = too_long ? std::sqrt(d.stiffness / k) : std::sqrt(k / d.stiffness);
    const double r_p = too_long ? std::sqrt(1.0 / s.pressure) : std::sqrt(s.pressure / 100.0);
    const double r_f = too_long ? s.dt_fraction / d.dt_fraction : d.dt_fraction / s.dt_fraction;
    if (r_p > r_k && r_p > r_f) return "grid.pressure: " + format_g6(s.pressure);
    if (r_f > r_k) return "scene.dt_fraction: " + format_g6(s.dt_fraction);
    return "scene.stiffness: " + (s.auto_stiffness ? std::string("\"auto\"") : format_g6(s.stiffness));
}

// The whole scene at every state point of the grid, checked by the engine itself, then
// its time step and the step counts of the run lengths.
void check_scenes(const SweepConfig& c) {
    bool layer_checked = false;
    auto check = [&](double p, double f, double a) {
        SceneParams s = c.scene;
        s.pressure = p, s.frequency = f, s.amplitude = a;
        const std::string at =
            " (at pressure " + show(json(p)) + ", frequency " + show(json(f)) + ", amplitude " + show(json(a)) + ")";
        const auto scene_of = [&at](const SceneParams& params) {
            try {
                return make_scene(params);
            } catch (const std::exception& e) {
                throw ConfigError("scene." + std::string(e.what()) + at);
            }
        };
        // The time step first (it does not depend on the vibration): a time step too long
        // is the stiffness's fault, not the frequency's whose period it exceeds.
        SceneParams still = s;
        still.frequency = 0.0, still.amplitude = 0.0;
        const Scene base = scene_of(still);
        if (!(base.dt <= max_dt))
            throw ConfigError(dt_culprit(s, true) + " gives a time step dt = " + format_g6(base.dt) + " d/V (k_n = " +
                              format_g6(base.k_n) + "), longer than " + format_g6(max_dt) +
                              " d/V: a sphere at the shear speed would move more than " + format_g6(max_dt) +
                              " d in one step" + at);
        if (!layer_checked) {
            layer_checked = true;
            const double layer = s.particles * base.mass / (base.area * 0.64);
            if (layer < min_layer) {
                const auto least = static_cast<long long>(std::ceil(min_layer * base.area * 0.64 / base.mass));
                fail("scene.particles", std::to_string(s.particles) + " is too few for a " + std::to_string(s.wall_nx) +
                                            " x " + std::to_string(s.wall_ny) + " box: the layer would be " +
                                            format_g6(layer) + " d thick at random close packing, less than " +
                                            format_g6(min_layer) + " d; use at least " + std::to_string(least) +
                                            " particles (or smaller wall_cells)");
            }
        }
        const Scene scene = scene_of(s);
        if (!(1.0 / scene.dt <= max_steps_per_time))
            throw ConfigError(dt_culprit(s, false) + " gives a time step dt = " + format_g6(scene.dt) + " d/V (k_n = " +
                              format_g6(scene.k_n) + "): more than " + format_g6(max_steps_per_time) + " steps per d/V" + at);
        const RunParams& r = c.run;
        std::vector<std::pair<const char*, double>> lengths = {
            {"run.transient", r.transient}, {"run.production", r.production},
            {"run.checkpoint_interval", r.checkpoint_interval}};
        if (r.target_error > 0) lengths.emplace_back("run.max_production", r.max_production);
        const double window = std::max(r.production, r.target_error > 0 ? r.max_production : 0.0);
        for (const auto& [key, length] : lengths) {
            const double steps = length / scene.dt;
            if (!(steps <= max_steps))
                fail(key, format_g6(length) + " d/V is " + format_g6(steps) + " time steps at dt = " + format_g6(scene.dt) +
                              " d/V, more than the limit of " + format_g6(max_steps) + at);
        }
        if (!((r.transient + window) / scene.dt <= max_steps))
            fail(r.transient > window ? "run.transient" : (r.target_error > 0 ? "run.max_production" : "run.production"),
                 "run.transient + the window = " + format_g6(r.transient + window) + " d/V is " +
                     format_g6((r.transient + window) / scene.dt) + " time steps at dt = " + format_g6(scene.dt) +
                     " d/V, more than the limit of " + format_g6(max_steps) + at);
    };
    for (double p : c.pressure.values) {
        check(p, 0.0, 0.0);
        for (double f : c.frequency.values)
            if (f > 0)
                for (double a : c.amplitude.values) check(p, f, a);
    }
}

}  // namespace

void check_setting_scenes(const SweepConfig& c) {
    for (const Settings& s : setting_combinations(c)) {
        SweepConfig t = c;
        apply_settings(s, t.scene, t.run);
        if (!c.settings.any()) {
            check_scenes(t);
            continue;
        }
        try {
            check_scenes(t);
        } catch (const ConfigError& e) {
            std::ostringstream os;
            os << e.what() << " (with particles " << s.particles << ", wall_cells [" << s.wall_nx << ", " << s.wall_ny
               << "], stiffness " << s.stiffness << ", dt_fraction " << s.dt_fraction << ", production " << s.production
               << ")";
            throw ConfigError(os.str());
        }
    }
}

}  // namespace vibroshear::config_parsing
