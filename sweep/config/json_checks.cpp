// Reading the config's JSON values with checks (see parse.hpp): every failure a
// ConfigError naming the key path and the value, e.g. "scene.restitution: 1.5 is outside (0, 1]".
#include "sweep/config/parse.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <string>

namespace vibroshear::config_parsing {

std::string join(const std::string& path, const std::string& key) { return path.empty() ? key : path + "." + key; }

std::string show(const json& v) {
    if (v.is_array()) {
        std::string s = "[";
        for (std::size_t i = 0; i < v.size(); ++i) s += (i ? ", " : "") + show(v[i]);
        return s + "]";
    }
    if (v.is_object()) {
        std::string s = "{";
        bool first = true;
        for (const auto& [k, x] : v.items()) {
            s += (first ? "" : ", ") + json(k).dump() + ": " + show(x);
            first = false;
        }
        return s + "}";
    }
    if (v.is_number_float()) {
        const double x = v.get<double>();
        if (std::isnan(x)) return "nan";
        if (std::isinf(x)) return x > 0 ? "inf" : "-inf";
        std::string s = v.dump();
        if (s.size() > 2 && s.ends_with(".0")) s.resize(s.size() - 2);
        return s;
    }
    return v.dump();
}

std::string kind_of(const json& v) {
    switch (v.type()) {
        case json::value_t::null: return "null";
        case json::value_t::boolean: return "a boolean";
        case json::value_t::string: return "a string";
        case json::value_t::array: return "an array";
        case json::value_t::object: return "an object";
        case json::value_t::number_integer:
        case json::value_t::number_unsigned:
        case json::value_t::number_float: return "a number";
        default: return "not a JSON value";
    }
}

[[noreturn]] void fail(const std::string& path, const std::string& what) { throw ConfigError(path + ": " + what); }

[[noreturn]] void wrong_type(const json& v, const std::string& path, const std::string& expected) {
    fail(path, show(v) + " is " + kind_of(v) + ", expected " + expected);
}

double number(const json& v, const std::string& path) {
    if (!v.is_number()) wrong_type(v, path, "a number");
    const double x = v.get<double>();
    if (!std::isfinite(x)) fail(path, show(v) + " is not a finite number");
    return x;
}

// An integer in [lo, hi]; an integral float such as 3150.0 or 1e3 counts as an integer.
long long integer_value(const json& v, const std::string& path, long long lo, long long hi) {
    if (!v.is_number()) wrong_type(v, path, "an integer");
    long long n = 0;
    if (v.is_number_unsigned()) {
        const auto u = v.get<std::uint64_t>();
        if (u > static_cast<std::uint64_t>(hi)) fail(path, show(v) + " is too large (at most " + std::to_string(hi) + ")");
        n = static_cast<long long>(u);
    } else if (v.is_number_integer()) {
        n = v.get<std::int64_t>();
    } else {
        const double x = v.get<double>();
        if (!std::isfinite(x) || x != std::floor(x)) fail(path, show(v) + " is not an integer");
        if (x < static_cast<double>(lo)) fail(path, show(v) + " must be >= " + std::to_string(lo));
        if (x > 9e18) fail(path, show(v) + " is too large (at most " + std::to_string(hi) + ")");
        n = static_cast<long long>(x);
    }
    if (n > hi) fail(path, show(v) + " is too large (at most " + std::to_string(hi) + ")");
    if (n < lo) fail(path, show(v) + " must be >= " + std::to_string(lo));
    return n;
}

std::uint64_t unsigned64(const json& v, const std::string& path) {
    if (!v.is_number()) wrong_type(v, path, "a non-negative integer");
    if (v.is_number_unsigned()) return v.get<std::uint64_t>();
    if (v.is_number_integer()) fail(path, show(v) + " is negative, expected a non-negative integer");
    const double x = v.get<double>();
    if (!std::isfinite(x) || x != std::floor(x)) fail(path, show(v) + " is not an integer");
    if (x < 0) fail(path, show(v) + " is negative, expected a non-negative integer");
    if (x >= 18446744073709551616.0) fail(path, show(v) + " does not fit in 64 bits");
    return static_cast<std::uint64_t>(x);
}

void Section::unknown(const std::string& key) const {
    std::string best;
    std::size_t best_d = SIZE_MAX;
    for (const auto& k : keys_) {
        const std::size_t d = edit_distance(key, k);
        if (d < best_d) best_d = d, best = k;
    }
    std::string msg = "unknown key \"" + path(key) + "\"";
    if (!best.empty() && best_d <= std::max<std::size_t>(2, best.size() / 2)) {
        msg += " (did you mean \"" + best + "\"?)";
    } else {
        msg += " (known keys:";
        for (const auto& k : keys_) msg += " \"" + k + "\"";
        msg += ")";
    }
    throw ConfigError(msg);
}

}  // namespace vibroshear::config_parsing
