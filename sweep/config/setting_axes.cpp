// Numerical settings given as sweep axes (scene.particles, scene.stiffness,
// scene.dt_fraction, run.production): taken out of the JSON as axes, and their
// combinations as jobs run them.
#include "sweep/config/parse.hpp"

#include <algorithm>
#include <cmath>
#include <string>
#include <string_view>
#include <vector>

namespace vibroshear {

namespace config_parsing {

void take_setting_axes(json& j, SweepConfig& c) {
    struct Key {
        const char* section;
        const char* key;
        Axis SettingAxes::*axis;
    };
    for (const Key k : {Key{"scene", "particles", &SettingAxes::particles}, Key{"scene", "stiffness", &SettingAxes::stiffness},
                        Key{"scene", "dt_fraction", &SettingAxes::dt_fraction},
                        Key{"run", "production", &SettingAxes::production}}) {
        if (!j.is_object() || !j.contains(k.section) || !j[k.section].is_object()) continue;
        json& sec = j[k.section];
        if (!sec.contains(k.key) || !(sec[k.key].is_array() || sec[k.key].is_object())) continue;
        const std::string path = std::string(k.section) + "." + k.key;
        Axis axis = parse_axis(sec[k.key], path, [](double) { return true; }, "");
        for (std::size_t i = 0; i < axis.values.size(); ++i) {
            json one = j;
            for (const char* other : {"particles", "stiffness", "dt_fraction", "production"})
                if (one[k.section].contains(other) &&
                    (one[k.section][other].is_array() || one[k.section][other].is_object()))
                    one[k.section].erase(other);
            one[k.section][k.key] = axis.values[i];
            if (std::string_view(k.key) == "particles") {
                const double n = axis.values[i];
                if (n != std::floor(n)) fail(path + "[" + std::to_string(i) + "]", show(json(n)) + " is not an integer");
                one[k.section][k.key] = static_cast<long long>(n);
            }
            try {
                SweepConfig probe;
                if (std::string_view(k.section) == "scene") parse_scene(one["scene"], probe.scene);
                else parse_run(one["run"], probe.run, probe.replicas, probe.reference_replicas);
            } catch (const ConfigError& e) {
                throw ConfigError(std::string(e.what()) + " (value " + std::to_string(i) + " of the axis " + path + ")");
            }
        }
        if (std::string_view(k.key) == "particles")
            for (double& n : axis.values) n = std::floor(n);
        sec[k.key] = std::string_view(k.key) == "particles" ? json(static_cast<long long>(axis.values.front()))
                                                           : json(axis.values.front());
        c.settings.*(k.axis) = std::move(axis);
    }
}

}  // namespace config_parsing

std::vector<Settings> setting_combinations(const SweepConfig& c) {
    auto values = [](const Axis& a, double plain) { return a.values.empty() ? std::vector<double>{plain} : a.values; };
    const auto ns = values(c.settings.particles, c.scene.particles);
    const auto ks = values(c.settings.stiffness, c.scene.stiffness);
    const auto dts = values(c.settings.dt_fraction, c.scene.dt_fraction);
    const auto ws = values(c.settings.production, c.run.production);
    const double n_max = *std::max_element(ns.begin(), ns.end());
    std::vector<Settings> out;
    for (const double n : ns)
        for (const double k : ks)
            for (const double dt : dts)
                for (const double w : ws) {
                    Settings s;
                    s.particles = static_cast<int>(n);
                    s.wall_nx = c.scene.wall_nx;
                    s.wall_ny = c.scene.wall_ny;
                    if (n < n_max) {
                        const double scale = std::cbrt(n / n_max);
                        s.wall_nx = std::max(4, static_cast<int>(std::lround(c.scene.wall_nx * scale)));
                        s.wall_ny = std::max(6, 2 * static_cast<int>(std::lround(c.scene.wall_ny * scale / 2.0)));
                    }
                    s.stiffness = k;
                    s.dt_fraction = dt;
                    s.production = w;
                    out.push_back(s);
                }
    return out;
}

void apply_settings(const Settings& s, SceneParams& scene, RunParams& run) {
    scene.particles = s.particles;
    scene.wall_nx = s.wall_nx;
    scene.wall_ny = s.wall_ny;
    scene.stiffness = s.stiffness;
    scene.dt_fraction = s.dt_fraction;
    run.production = s.production;
}

}  // namespace vibroshear
