// The sweep config: JSON -> SweepConfig, with every value checked before anything runs,
// and back (to_json), plus a readable diff of two resolved configs.
#include "sweep/config/config.hpp"

#include <algorithm>
#include <cerrno>
#include <climits>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <functional>
#include <iterator>
#include <set>
#include <stdexcept>
#include <string_view>
#include <utility>

namespace vibroshear {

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

using json = nlohmann::json;

constexpr std::size_t max_jobs = 100000;

std::string join(const std::string& path, const std::string& key) { return path.empty() ? key : path + "." + key; }

// Compact JSON for messages: [1, 10], {"logspace": [1, 100, 3]}; 10 rather than 10.0.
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
    [[noreturn]] void unknown(const std::string& key) const {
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
    const json& j_;
    std::string path_;
    std::vector<std::string> keys_;
};

const auto positive = [](double x) { return x > 0; };
const auto non_negative = [](double x) { return x >= 0; };
const auto unit_open_closed = [](double x) { return x > 0 && x <= 1; };

void parse_scene(const json& j, SceneParams& s) {
    const Section sec(j, "scene", {"particles", "restitution", "friction", "tangential_stiffness", "stiffness", "dt_fraction",
                                   "gravity", "wall_cells", "initial_packing", "skin", "max_overlap", "contact_law",
                                   "dispersity", "overlap_model", "overlap_margin"});
    s.particles = sec.integer("particles", s.particles, 1);
    if (const json* law = sec.find("contact_law")) {
        const std::string p = sec.path("contact_law");
        if (!law->is_string()) wrong_type(*law, p, "a string, \"linear\" or \"hertz\"");
        if (*law == "linear") s.contact_law = ContactLaw::linear;
        else if (*law == "hertz") s.contact_law = ContactLaw::hertz;
        else fail(p, show(*law) + " is not a contact law: use \"linear\" or \"hertz\"");
    }
    s.restitution = sec.num("restitution", s.restitution, unit_open_closed, "is outside (0, 1]");
    s.friction = sec.num("friction", s.friction, non_negative, "must be >= 0");
    s.tangential_stiffness = sec.num("tangential_stiffness", s.tangential_stiffness, unit_open_closed,
                                     "k_t/k_n is outside (0, 1]");
    if (const json* k = sec.find("stiffness"); k && k->is_string()) {
        if (k->get<std::string>() != "auto")
            fail(sec.path("stiffness"), show(*k) + " is neither a number (k_n/(p d)) nor \"auto\"");
        s.auto_stiffness = true;  // from the study's 1e4 p d up, as the predicted overlap needs
        s.overlap_model = OverlapModel::calibrated;
        s.overlap_margin = default_overlap_margin;
    } else {
        s.stiffness = sec.num("stiffness", s.stiffness, positive, "must be > 0");
    }
    s.max_overlap = sec.num("max_overlap", s.max_overlap, [](double x) { return x > 0 && x < 0.3; },
                            "is outside (0, 0.3) d (0.3 d is the overlap that fails a job)");
    // How auto stiffness predicts the peak overlap, and the margin it keeps under max_overlap.
    if (const json* m = sec.find("overlap_model")) {
        const std::string p = sec.path("overlap_model");
        if (!m->is_string()) wrong_type(*m, p, "a string, \"calibrated\" or \"impact\"");
        if (!s.auto_stiffness) fail(p, show(*m) + " is given but scene.stiffness is not \"auto\"");
        if (*m == "calibrated") s.overlap_model = OverlapModel::calibrated;
        else if (*m == "impact") s.overlap_model = OverlapModel::impact, s.overlap_margin = 1.0;
        else fail(p, show(*m) + " is not an overlap model: use \"calibrated\" or \"impact\"");
    }
    if (const json* m = sec.find("overlap_margin")) {
        if (s.overlap_model != OverlapModel::calibrated)
            fail(sec.path("overlap_margin"), show(*m) + " is given but the overlap model is not calibrated (scene.stiffness "
                                             "\"auto\" with scene.overlap_model \"calibrated\")");
        s.overlap_margin = sec.num("overlap_margin", s.overlap_margin, [](double x) { return x >= 1 && x <= 10; },
                                   "is outside [1, 10]");
    }
    s.dt_fraction = sec.num("dt_fraction", s.dt_fraction, [](double x) { return x > 0 && x <= 0.1; }, "is outside (0, 0.1]");
    s.gravity = sec.num("gravity", s.gravity, non_negative, "must be >= 0");
    if (const json* w = sec.find("wall_cells")) {
        const std::string p = sec.path("wall_cells");
        if (!w->is_array()) wrong_type(*w, p, "an array [nx, ny]");
        if (w->size() != 2) fail(p, show(*w) + " needs exactly two integers [nx, ny]");
        s.wall_nx = static_cast<int>(integer_value((*w)[0], p + "[0]", 3, INT_MAX));
        s.wall_ny = static_cast<int>(integer_value((*w)[1], p + "[1]", 2, INT_MAX));
        if (s.wall_ny % 2 != 0) fail(p + "[1]", show((*w)[1]) + " must be even (rows of the hexagonal walls)");
    }
    s.initial_packing = sec.num("initial_packing", s.initial_packing, [](double x) { return x > 0 && x <= 0.4; },
                                "is outside (0, 0.4]");
    // Size dispersity: {"distribution": "uniform", "width": w}, diameters uniform in
    // [1 - w/2, 1 + w/2] d (w = 0: all d).
    if (const json* v = sec.find("dispersity")) {
        const std::string p = sec.path("dispersity");
        if (!v->is_object()) wrong_type(*v, p, "an object {\"distribution\": \"uniform\", \"width\": w}");
        const Section dis(*v, p, {"distribution", "width"});
        if (const json* d = dis.find("distribution")) {
            if (!d->is_string()) wrong_type(*d, dis.path("distribution"), "a string, \"uniform\"");
            if (*d != "uniform") fail(dis.path("distribution"), show(*d) + " is not a distribution: use \"uniform\"");
        }
        s.dispersity = dis.num("width", s.dispersity, [](double x) { return x >= 0 && x <= 1; },
                               "is outside [0, 1] (diameters uniform in [1 - w/2, 1 + w/2] d)");
    }
    s.skin = sec.num("skin", s.skin, unit_open_closed, "is outside (0, 1]");
}

// run.replicas: a count, or {"min": a, "max": b} (adaptive: at least a, at least 2, so that a
// point's error holds the spread between its runs; more in rounds up to b where the phase
// is undetermined).
void parse_replicas(const Section& sec, int& replicas, int& replicas_max) {
    const json* v = sec.find("replicas");
    if (v == nullptr) {
        replicas_max = replicas;
        return;
    }
    const std::string p = sec.path("replicas");
    if (!v->is_object()) {
        replicas = replicas_max = static_cast<int>(integer_value(*v, p, 1, INT_MAX));
        return;
    }
    const Section r(*v, p, {"min", "max"});
    if (!r.find("min") || !r.find("max"))
        fail(p, show(*v) + " needs both \"min\" and \"max\" (or give one number of replicas)");
    replicas = static_cast<int>(integer_value(*r.find("min"), r.path("min"), 2, 1000));
    replicas_max = static_cast<int>(integer_value(*r.find("max"), r.path("max"), 2, 1000));
    if (replicas_max < replicas)
        fail(r.path("max"), std::to_string(replicas_max) + " is fewer than run.replicas.min (" +
                                std::to_string(replicas) + ")");
}

void parse_run(const json& j, RunParams& r, int& replicas, int& reference_replicas, int* replicas_max = nullptr) {
    const Section sec(j, "run", {"transient", "production", "sample_interval", "checkpoint_interval", "histogram_bins",
                                 "replicas", "reference_replicas", "target_error", "max_production", "start"});
    int most = replicas;
    parse_replicas(sec, replicas, most);
    if (replicas_max != nullptr) *replicas_max = most;
    reference_replicas = static_cast<int>(sec.integer("reference_replicas", replicas, 1));
    if (const json* v = sec.find("start")) {
        const std::string p = sec.path("start");
        if (!v->is_string()) wrong_type(*v, p, "a string, \"dense\" or \"dilated\"");
        if (*v == "dense") r.start = StartKind::dense;
        else if (*v == "dilated") r.start = StartKind::dilated;
        else fail(p, show(*v) + " is not a start: use \"dense\" (at rest, compressed by the load) or \"dilated\" "
                                "(random velocities of the vibration's speed)");
    }
    if (reference_replicas < replicas)
        fail(sec.path("reference_replicas"), std::to_string(reference_replicas) + " is fewer than run.replicas (" +
                                                 std::to_string(replicas) +
                                                 "): a reference point has at least the replicas of the others");
    r.transient = sec.num("transient", r.transient, non_negative, "must be >= 0");
    r.production = sec.num("production", r.production, positive, "must be > 0");
    r.sample_interval = sec.num("sample_interval", r.sample_interval, positive, "must be > 0");
    if (r.sample_interval > r.production)
        fail(sec.path("sample_interval"), show(json(r.sample_interval)) + " is longer than run.production (" +
                                              show(json(r.production)) + ")");
    r.checkpoint_interval = sec.num("checkpoint_interval", r.checkpoint_interval, positive, "must be > 0");
    r.histogram_bins = sec.integer("histogram_bins", r.histogram_bins, 1);
    // Adaptive production (sweep/run/job_runner.hpp): max_production only with target_error > 0.
    r.target_error = sec.num("target_error", r.target_error, non_negative, "must be >= 0 (0: off)");
    if (r.target_error > 0) {
        r.max_production = sec.num("max_production", 4.0 * r.production, positive, "must be > 0");
        if (r.max_production < r.production)
            fail(sec.path("max_production"), show(json(r.max_production)) + " is shorter than run.production (" +
                                                 show(json(r.production)) + ")");
    } else if (const json* v = sec.find("max_production")) {
        fail(sec.path("max_production"),
             show(*v) + " is given but run.target_error is " + show(json(r.target_error)) +
                 " (off): the cap applies to adaptive production only; set run.target_error > 0 or remove it");
    }
}

// A list, {"linspace": [a, b, n]} or {"logspace": [a, b, n]}; every value must satisfy ok.
Axis parse_axis(const json& v, const std::string& path, const std::function<bool(double)>& ok, const std::string& rule) {
    Axis a;
    if (v.is_array()) {
        if (v.empty()) fail(path, "[] is empty, expected at least one value");
        if (v.size() > max_jobs) fail(path, std::to_string(v.size()) + " values is more than " + std::to_string(max_jobs));
        for (std::size_t i = 0; i < v.size(); ++i) {
            const std::string p = path + "[" + std::to_string(i) + "]";
            const double x = number(v[i], p);
            if (!ok(x)) fail(p, show(v[i]) + " " + rule);
            a.values.push_back(x);
        }
        return a;
    }
    if (!v.is_object())
        wrong_type(v, path, "a list of numbers, {\"linspace\": [a, b, n]} or {\"logspace\": [a, b, n]}");
    const Section sec(v, path, {"linspace", "logspace"});
    if (v.size() != 1) fail(path, show(v) + " needs exactly one of \"linspace\" or \"logspace\"");
    const std::string key = v.begin().key();
    const std::string p = sec.path(key);
    const json& t = v.begin().value();
    a.kind = key == "linspace" ? Axis::Kind::linspace : Axis::Kind::logspace;
    if (!t.is_array() || t.size() != 3) fail(p, show(t) + " is not of the form [a, b, n]");
    const double lo = number(t[0], p + "[0]"), hi = number(t[1], p + "[1]");
    if (!t[2].is_number() || (t[2].is_number_float() && t[2].get<double>() != std::floor(t[2].get<double>())))
        fail(p, show(t) + " needs an integer n");
    const double nd = t[2].get<double>();
    if (nd < 1) fail(p, show(t) + " needs n >= 1");
    if (nd > static_cast<double>(max_jobs)) fail(p, show(t) + " needs n <= " + std::to_string(max_jobs));
    const auto n = static_cast<std::size_t>(nd);
    if (n > 1 && lo > hi) fail(p, show(t) + " needs a <= b");
    if (a.kind == Axis::Kind::logspace && (lo <= 0 || hi <= 0)) fail(p, show(t) + " needs a > 0 and b > 0");
    for (std::size_t i = 0; i < n; ++i) {
        double x = lo;
        if (i + 1 == n && n > 1) {
            x = hi;
        } else if (i > 0) {
            const double frac = static_cast<double>(i) / static_cast<double>(n - 1);
            x = a.kind == Axis::Kind::linspace ? lo + static_cast<double>(i) * ((hi - lo) / static_cast<double>(n - 1))
                                               : lo * std::pow(hi / lo, frac);
        }
        if (!std::isfinite(x)) fail(p, show(t) + " gives the non-finite value " + show(json(x)));
        if (!ok(x)) fail(p, show(t) + " gives the value " + show(json(x)) + ", which " + rule);
        a.values.push_back(x);
    }
    return a;
}

std::size_t distinct(std::vector<double> v, bool positive_only) {
    if (positive_only) std::erase_if(v, [](double x) { return !(x > 0); });
    std::sort(v.begin(), v.end());
    return static_cast<std::size_t>(std::unique(v.begin(), v.end()) - v.begin());
}

// grid.refine: {"boundaries": ["weakening", "superlubric"], "ratio": r, "max_points": n}.
void parse_refine(const json& v, const std::string& path, RefineParams& r) {
    const Section sec(v, path, {"boundaries", "ratio", "max_points"});
    const json* b = sec.find("boundaries");
    if (!b) fail(sec.path("boundaries"), "missing; name the boundaries to bracket: [\"weakening\", \"superlubric\"]");
    if (!b->is_array() || b->empty()) wrong_type(*b, sec.path("boundaries"), "a non-empty list of boundary names");
    for (std::size_t i = 0; i < b->size(); ++i) {
        const std::string p = sec.path("boundaries") + "[" + std::to_string(i) + "]";
        const json& name = (*b)[i];
        if (!name.is_string()) wrong_type(name, p, "a string, \"weakening\" or \"superlubric\"");
        Boundary x;
        if (name == "weakening") x = Boundary::weakening;
        else if (name == "superlubric") x = Boundary::superlubric;
        else fail(p, show(name) + " is not a boundary: use \"weakening\" or \"superlubric\"");
        if (std::find(r.boundaries.begin(), r.boundaries.end(), x) != r.boundaries.end())
            fail(p, show(name) + " is named twice");
        r.boundaries.push_back(x);
    }
    r.ratio = sec.num("ratio", r.ratio, [](double x) { return x > 1 && x <= 10; }, "is outside (1, 10]");
    r.max_points = sec.integer("max_points", r.max_points, 1);
    if (r.max_points > 64) fail(sec.path("max_points"), std::to_string(r.max_points) + " is more than 64");
}

void parse_grid(const json* j, SweepConfig& c) {
    const std::string forms = "a list, {\"linspace\": [a, b, n]} or {\"logspace\": [a, b, n]}";
    if (!j) fail("grid", "missing; the grid needs the axes \"pressure\", \"frequency\" and \"amplitude\", each " + forms);
    const Section sec(*j, "grid", {"pressure", "frequency", "amplitude", "refine", "gamma_min", "u_max"});
    auto axis = [&](const std::string& key, const std::function<bool(double)>& ok, const std::string& rule) {
        const json* v = sec.find(key);
        if (!v) fail(sec.path(key), "missing; every axis is required: " + forms);
        return parse_axis(*v, sec.path(key), ok, rule);
    };
    c.pressure = axis("pressure", positive, "must be > 0");
    c.frequency = axis("frequency", non_negative, "must be >= 0");
    const bool vibrated = std::any_of(c.frequency.values.begin(), c.frequency.values.end(), positive);
    if (vibrated)
        c.amplitude = axis("amplitude", positive, "must be > 0 (the frequency axis has values > 0)");
    else
        c.amplitude = axis("amplitude", non_negative, "must be >= 0");

    c.gamma_min = sec.num("gamma_min", c.gamma_min, non_negative, "must be >= 0 (0: every point runs)");
    c.u_max = sec.num("u_max", c.u_max, non_negative, "must be >= 0 (0: every point runs)");
    if (const json* v = sec.find("refine")) parse_refine(*v, sec.path("refine"), c.refine);

    const std::size_t np = distinct(c.pressure.values, false);
    const std::size_t nf = distinct(c.frequency.values, true);
    const std::size_t na = distinct(c.amplitude.values, false);
    double combinations = 1;
    for (const Axis* a : {&c.settings.particles, &c.settings.stiffness, &c.settings.dt_fraction, &c.settings.production})
        if (!a->values.empty()) combinations *= static_cast<double>(a->values.size());
    const double jobs = static_cast<double>(np) *
                        (static_cast<double>(nf) * static_cast<double>(na) * static_cast<double>(c.replicas) +
                         static_cast<double>(c.reference_replicas)) *
                        combinations;
    if (jobs > static_cast<double>(max_jobs))
        fail("grid", std::to_string(static_cast<unsigned long long>(jobs)) + " jobs (" + std::to_string(np) +
                         " pressures x (" + std::to_string(nf) + " frequencies > 0 x " + std::to_string(na) +
                         " amplitudes x " + std::to_string(c.replicas) + " replicas + 1 reference x " +
                         std::to_string(c.reference_replicas) + " replicas" +
                         (c.settings.any() ? " x " + std::to_string(static_cast<long long>(combinations)) +
                                                 " combinations of the setting axes"
                                           : "") +
                         ") is more than the limit of " + std::to_string(max_jobs));
}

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

json axis_json(const Axis& a) {
    if (a.kind == Axis::Kind::list || a.values.empty()) return a.values;
    // Endpoints of an expanded space are exactly a and b, so [a, b, n] is recovered from the values.
    return json{{a.kind == Axis::Kind::linspace ? "linspace" : "logspace",
                 json::array({a.values.front(), a.values.back(), a.values.size()})}};
}

void walk(const json& a, const json& b, const std::string& path, std::vector<std::string>& out) {
    if (a == b) return;
    if (a.is_object() && b.is_object()) {
        for (const auto& [k, v] : a.items()) {
            const auto it = b.find(k);
            if (it == b.end())
                out.push_back(join(path, k) + ": " + show(v) + " -> (absent)");
            else
                walk(v, *it, join(path, k), out);
        }
        for (const auto& [k, v] : b.items())
            if (!a.contains(k)) out.push_back(join(path, k) + ": (absent) -> " + show(v));
        return;
    }
    out.push_back((path.empty() ? "config" : path) + ": " + show(a) + " -> " + show(b));
}

std::pair<std::size_t, std::size_t> line_column(const std::string& text, std::size_t byte) {
    const std::size_t pos = std::min(byte > 0 ? byte - 1 : 0, text.size());
    std::size_t line = 1, line_start = 0;
    for (std::size_t i = 0; i < pos; ++i)
        if (text[i] == '\n') ++line, line_start = i + 1;
    return {line, pos - line_start + 1};
}

// The setting keys that accept an axis: each given as a list or a space is parsed as an
// axis (every value checked like the plain key, by parsing it as one) and replaced by its
// first value for the plain parse.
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

}  // namespace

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

namespace {
// Every combination of the settings checked as a scene (check_scenes), naming the
// combination when one is refused.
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

json to_json(const SweepConfig& c) {
    const SceneParams& s = c.scene;
    const RunParams& r = c.run;
    const AnalysisParams& a = c.analysis;
    json out{
        {"scene",
         {{"particles", s.particles},
          {"restitution", s.restitution},
          {"contact_law", contact_law_name(s.contact_law)},
          {"dispersity", {{"distribution", "uniform"}, {"width", s.dispersity}}},
          {"friction", s.friction},
          {"tangential_stiffness", s.tangential_stiffness},
          {"stiffness", s.auto_stiffness ? json("auto") : json(s.stiffness)},
          {"max_overlap", s.max_overlap},
          {"dt_fraction", s.dt_fraction},
          {"gravity", s.gravity},
          {"wall_cells", {s.wall_nx, s.wall_ny}},
          {"initial_packing", s.initial_packing},
          {"skin", s.skin}}},
        {"run",
         {{"transient", r.transient},
          {"production", r.production},
          {"sample_interval", r.sample_interval},
          {"checkpoint_interval", r.checkpoint_interval},
          {"histogram_bins", r.histogram_bins},
          {"replicas", c.replicas},
          {"reference_replicas", c.reference_replicas}}},
        {"grid",
         {{"pressure", axis_json(c.pressure)},
          {"frequency", axis_json(c.frequency)},
          {"amplitude", axis_json(c.amplitude)}}},
        {"seed", c.seed},
        {"bootstrap", {{"resamples", c.bootstrap.resamples}, {"confidence", c.bootstrap.confidence}}},
        {"analysis",
         {{"efficiency", a.efficiency},
          {"superlubric_mu", a.phase.superlubric_mu},
          {"weakening_ratio", a.phase.weakening_ratio},
          {"weakening_sigmas", a.phase.weakening_sigmas},
          {"drift_sigmas", a.drift_sigmas},
          {"fit_gamma_min", a.fit_gamma_min}}},
        {"output", {{"time_series", c.output.time_series}, {"snapshots", c.output.snapshot_times}}},
    };
    // The energy account likewise only when on.
    if (c.output.energy) out["output"]["energy"] = true;
    // Adaptive production only when on: a config without it resolves as it did before these
    // keys existed, so the journal of an earlier sweep still resumes (and the cap given with
    // target_error 0 is an error).
    if (r.target_error > 0) {
        out["run"]["target_error"] = r.target_error;
        out["run"]["max_production"] = r.max_production;
    }
    // Adaptive replicas, refinement, gamma_min, the start and the branch rule only when not at
    // their defaults, likewise.
    if (c.replicas_max > c.replicas) out["run"]["replicas"] = {{"min", c.replicas}, {"max", c.replicas_max}};
    if (r.start != StartKind::dense) out["run"]["start"] = start_name(r.start);
    if (c.refine.on()) {
        json names = json::array();
        for (const Boundary b : c.refine.boundaries) names.push_back(std::string(boundary_name(b)));
        out["grid"]["refine"] = {{"boundaries", names}, {"ratio", c.refine.ratio}, {"max_points", c.refine.max_points}};
    }
    if (c.gamma_min > 0) out["grid"]["gamma_min"] = c.gamma_min;
    if (c.u_max > 0) out["grid"]["u_max"] = c.u_max;
    if (s.auto_stiffness) {
        out["scene"]["overlap_model"] = overlap_model_name(s.overlap_model);
        out["scene"]["overlap_margin"] = s.overlap_margin;
    }
    if (!c.bootstrap.period_batches) out["bootstrap"]["period_batches"] = false;
    const AnalysisParams defaults;
    if (a.bistable_gap != defaults.bistable_gap || a.bistable_sigmas != defaults.bistable_sigmas) {
        out["analysis"]["bistable_gap"] = a.bistable_gap;
        out["analysis"]["bistable_sigmas"] = a.bistable_sigmas;
    }
    // Settings given as axes resolve as axes.
    const SettingAxes& x = c.settings;
    if (!x.particles.values.empty()) out["scene"]["particles"] = axis_json(x.particles);
    if (!x.stiffness.values.empty()) out["scene"]["stiffness"] = axis_json(x.stiffness);
    if (!x.dt_fraction.values.empty()) out["scene"]["dt_fraction"] = axis_json(x.dt_fraction);
    if (!x.production.values.empty()) out["run"]["production"] = axis_json(x.production);
    return out;
}

std::vector<std::string> describe_changes(const json& before, const json& after) {
    std::vector<std::string> out;
    walk(before, after, "", out);
    return out;
}

}  // namespace vibroshear
