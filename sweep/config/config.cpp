// The sweep config: JSON -> SweepConfig (parse_config, load_config), with every value
// checked before anything runs; the parts it is made of are declared in parse.hpp.
#include "sweep/config/config.hpp"

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <iterator>
#include <set>
#include <string>
#include <string_view>
#include <utility>

#include "sweep/config/parse.hpp"

namespace vibroshear {

using namespace config_parsing;

std::string_view boundary_name(Boundary b) { return b == Boundary::superlubric ? "superlubric" : "weakening"; }

std::string format_g6(double x) {
    char buf[40];
    std::snprintf(buf, sizeof buf, "%.6g", x);
    return buf;
}

// Optimal string alignment distance: insertions, deletions, substitutions and
// transpositions of neighbours ("sede" is one edit from "seed") each cost 1.
std::size_t edit_distance(std::string_view a, std::string_view b) {
    std::vector<std::vector<std::size_t>> d(a.size() + 1, std::vector<std::size_t>(b.size() + 1));
    for (std::size_t i = 0; i <= a.size(); ++i) d[i][0] = i;
    for (std::size_t j = 0; j <= b.size(); ++j) d[0][j] = j;
    for (std::size_t i = 1; i <= a.size(); ++i)
        for (std::size_t j = 1; j <= b.size(); ++j) {
            d[i][j] = std::min({d[i - 1][j] + 1, d[i][j - 1] + 1, d[i - 1][j - 1] + (a[i - 1] == b[j - 1] ? 0u : 1u)});
            if (i > 1 && j > 1 && a[i - 1] == b[j - 2] && a[i - 2] == b[j - 1])
                d[i][j] = std::min(d[i][j], d[i - 2][j - 2] + 1);
        }
    return d[a.size()][b.size()];
}

namespace {

// The line and column (both from 1) in `text` of a JSON parse error at byte `byte`.
std::pair<std::size_t, std::size_t> line_column(const std::string& text, std::size_t byte) {
    const std::size_t pos = std::min(byte > 0 ? byte - 1 : 0, text.size());
    std::size_t line = 1, line_start = 0;
    for (std::size_t i = 0; i < pos; ++i)
        if (text[i] == '\n') ++line, line_start = i + 1;
    return {line, pos - line_start + 1};
}

}  // namespace

SweepConfig parse_config(const json& given) {
    SweepConfig c;
    json j = given;
    take_setting_axes(j, c);
    const Section top(j, "", {"scene", "run", "grid", "seed", "bootstrap", "analysis", "output"});
    if (const json* v = top.find("scene")) parse_scene(*v, c.scene);
    c.replicas_max = c.replicas;
    if (const json* v = top.find("run")) parse_run(*v, c.run, c.replicas, c.reference_replicas, &c.replicas_max);
    parse_grid(top.find("grid"), c);
    if (const json* v = top.find("seed")) c.seed = unsigned64(*v, "seed");
    if (const json* v = top.find("bootstrap")) {
        const Section sec(*v, "bootstrap", {"resamples", "confidence", "period_batches"});
        c.bootstrap.resamples = sec.integer("resamples", c.bootstrap.resamples, 10);
        if (const json* b = sec.find("period_batches")) {
            if (!b->is_boolean()) wrong_type(*b, sec.path("period_batches"), "a boolean");
            c.bootstrap.period_batches = b->get<bool>();
        }
        c.bootstrap.confidence = sec.num("confidence", c.bootstrap.confidence, [](double x) { return x > 0 && x < 1; },
                                         "is outside (0, 1)");
    }
    if (const json* v = top.find("analysis")) {
        const Section sec(*v, "analysis", {"efficiency", "superlubric_mu", "weakening_ratio", "weakening_sigmas",
                                           "drift_sigmas", "fit_gamma_min", "bistable_gap", "bistable_sigmas"});
        AnalysisParams& a = c.analysis;
        a.efficiency = sec.num("efficiency", a.efficiency, unit_open_closed, "is outside (0, 1]");
        a.phase.superlubric_mu = sec.num("superlubric_mu", a.phase.superlubric_mu, positive, "must be > 0");
        a.phase.weakening_ratio = sec.num("weakening_ratio", a.phase.weakening_ratio, unit_open_closed, "is outside (0, 1]");
        a.phase.weakening_sigmas = sec.num("weakening_sigmas", a.phase.weakening_sigmas, non_negative, "must be >= 0");
        a.drift_sigmas = sec.num("drift_sigmas", a.drift_sigmas, positive, "must be > 0");
        a.fit_gamma_min = sec.num("fit_gamma_min", a.fit_gamma_min, non_negative, "must be >= 0");
        a.bistable_gap = sec.num("bistable_gap", a.bistable_gap, positive, "must be > 0");
        a.bistable_sigmas = sec.num("bistable_sigmas", a.bistable_sigmas, non_negative, "must be >= 0");
    }
    if (const json* v = top.find("output")) {
        const Section sec(*v, "output", {"time_series", "snapshots", "energy"});
        if (const json* t = sec.find("time_series")) {
            if (!t->is_boolean()) wrong_type(*t, sec.path("time_series"), "a boolean");
            c.output.time_series = t->get<bool>();
        }
        if (const json* e = sec.find("energy")) {
            if (!e->is_boolean()) wrong_type(*e, sec.path("energy"), "a boolean");
            c.output.energy = e->get<bool>();
        }
        if (const json* s = sec.find("snapshots")) {
            const std::string p = sec.path("snapshots");
            if (!s->is_array()) wrong_type(*s, p, "an array of times");
            for (std::size_t i = 0; i < s->size(); ++i) {
                const std::string pi = p + "[" + std::to_string(i) + "]";
                const double x = number((*s)[i], pi);
                if (x < 0) fail(pi, show((*s)[i]) + " must be >= 0");
                c.output.snapshot_times.push_back(x);
            }
        }
    }
    check_setting_scenes(c);
    c.resolved = to_json(c);
    return c;
}

SweepConfig load_config(const std::filesystem::path& file) {
    const std::string name = file.string();
    std::ifstream in(file, std::ios::binary);
    if (!in) throw ConfigError(name + ": cannot open the config: " + std::strerror(errno));
    const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    if (in.bad()) throw ConfigError(name + ": cannot read the config: " + std::strerror(errno));

    // Duplicate keys are refused (JSON parsers silently keep one of them).
    struct Frame {
        bool object;
        std::string path, key;
        std::set<std::string> keys;
        std::size_t index = 0;
    };
    std::vector<Frame> stack;
    const json::parser_callback_t on_event = [&stack](int, json::parse_event_t ev, json& parsed) {
        using E = json::parse_event_t;
        auto child = [&stack]() -> std::string {
            if (stack.empty()) return "";
            const Frame& f = stack.back();
            return f.object ? join(f.path, f.key) : f.path + "[" + std::to_string(f.index) + "]";
        };
        auto counted = [&stack] {
            if (!stack.empty() && !stack.back().object) ++stack.back().index;
        };
        if (ev == E::object_start || ev == E::array_start) {
            stack.push_back({ev == E::object_start, child(), {}, {}, 0});
        } else if (ev == E::object_end || ev == E::array_end) {
            stack.pop_back();
            counted();
        } else if (ev == E::key) {
            const auto key = parsed.get<std::string>();
            if (!stack.back().keys.insert(key).second)
                throw ConfigError("duplicate key \"" + join(stack.back().path, key) + "\"");
            stack.back().key = key;
        } else {
            counted();
        }
        return true;
    };
    try {
        return parse_config(json::parse(text, on_event));
    } catch (const json::parse_error& e) {
        const auto [line, column] = line_column(text, e.byte);
        std::string what = e.what();
        const auto at = what.find("column ");
        const auto colon = at == std::string::npos ? std::string::npos : what.find(": ", at);
        if (colon != std::string::npos) what = what.substr(colon + 2);
        throw ConfigError(name + ":" + std::to_string(line) + ":" + std::to_string(column) + ": invalid JSON: " + what);
    } catch (const ConfigError& e) {
        throw ConfigError(name + ": " + e.what());
    }
}

}  // namespace vibroshear
