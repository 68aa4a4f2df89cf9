// The parts parse_config (sweep/config/config.cpp) is made of, shared by the config's
// source files only: reading JSON values with checks (json_checks.cpp: each failure a
// ConfigError naming the key path and the value), one section of keys (Section), the
// section parsers (sections.cpp), the checks of the whole scene at every state point
// (physics_checks.cpp) and the setting axes taken out of the JSON (setting_axes.cpp).
#pragma once

#include <algorithm>
#include <climits>
#include <cstdint>
#include <functional>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "engine/scene.hpp"
#include "sweep/config/config.hpp"
#include "sweep/config/job.hpp"

namespace vibroshear::config_parsing {

using json = nlohmann::json;

// "path.key", or "key" at the top.
std::string join(const std::string& path, const std::string& key);
// Compact JSON for messages: [1, 10], {"logspace": [1, 100, 3]}; 10 rather than 10.0.
std::string show(const json& v);
// "a number", "a string", ...: what a JSON value is, in messages.
std::string kind_of(const json& v);
// Throws ConfigError("<path>: <what>").
[[noreturn]] void fail(const std::string& path, const std::string& what);
// Throws ConfigError("<path>: <value> is <kind>, expected <expected>").
[[noreturn]] void wrong_type(const json& v, const std::string& path, const std::string& expected);
// A finite number.
double number(const json& v, const std::string& path);
// An integer in [lo, hi]; an integral float such as 3150.0 or 1e3 counts as an integer.
long long integer_value(const json& v, const std::string& path, long long lo, long long hi);
// A non-negative integer that fits in 64 bits.
std::uint64_t unsigned64(const json& v, const std::string& path);

// One JSON object of the config: it must be an object and hold only known keys.
class Section {
public:
    Section(const json& j, std::string path, std::vector<std::string> keys)
        : j_(j), path_(std::move(path)), keys_(std::move(keys)) {
        if (!j_.is_object()) wrong_type(j_, path_.empty() ? "config" : path_, "an object");
        for (const auto& [k, v] : j_.items())
            if (std::find(keys_.begin(), keys_.end(), k) == keys_.end()) unknown(k);
    }
    const json* find(const std::string& key) const {
        const auto it = j_.find(key);
        return it == j_.end() ? nullptr : &*it;
    }
    std::string path(const std::string& key) const { return join(path_, key); }

    // A number with a default, accepted when ok(x); otherwise "<path>: <value> <rule>".
    double num(const std::string& key, double def, const std::function<bool(double)>& ok, const std::string& rule) const {
        const json* v = find(key);
        if (!v) return def;
        const double x = number(*v, path(key));
        if (!ok(x)) fail(path(key), show(*v) + " " + rule);
        return x;
    }
    int integer(const std::string& key, int def, int lo) const {
        const json* v = find(key);
        return v ? static_cast<int>(integer_value(*v, path(key), lo, INT_MAX)) : def;
    }

private:
    [[noreturn]] void unknown(const std::string& key) const;
    const json& j_;
    std::string path_;
    std::vector<std::string> keys_;
};

inline constexpr auto positive = [](double x) { return x > 0; };
inline constexpr auto non_negative = [](double x) { return x >= 0; };
inline constexpr auto unit_open_closed = [](double x) { return x > 0 && x <= 1; };

// The sections (sections.cpp): each parsed into its struct over the defaults it is given.
void parse_scene(const json& j, SceneParams& s);
// run: replicas_max, when given, receives the most replicas of run.replicas {"min", "max"}.
void parse_run(const json& j, RunParams& r, int& replicas, int& reference_replicas, int* replicas_max = nullptr);
// A list, {"linspace": [a, b, n]} or {"logspace": [a, b, n]}; every value must satisfy ok.
Axis parse_axis(const json& v, const std::string& path, const std::function<bool(double)>& ok, const std::string& rule);
// grid: the three axes, grid.refine, gamma_min, u_max, and the limit on the number of jobs.
void parse_grid(const json* j, SweepConfig& c);

// Every combination of the settings checked as a scene (physics_checks.cpp), naming the
// combination when one is refused.
void check_setting_scenes(const SweepConfig& c);

// The setting keys that accept an axis (setting_axes.cpp): each given as a list or a space
// is parsed as an axis into c.settings (every value checked like the plain key, by parsing
// it as one) and replaced in `j` by its first value for the plain parse.
void take_setting_axes(json& j, SweepConfig& c);

}  // namespace vibroshear::config_parsing
