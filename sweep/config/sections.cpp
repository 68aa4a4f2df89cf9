// The config's sections parsed into their structs (scene, run, grid and its axes), every
// key checked against its rule (see parse.hpp; the keys: results_schema/config.schema.json).
#include "sweep/config/parse.hpp"

#include <algorithm>
#include <climits>
#include <cmath>
#include <string>

namespace vibroshear::config_parsing {

namespace {

// The most values of an axis, and of jobs in a grid.
constexpr std::size_t max_jobs = 100000;

}  // namespace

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
        s.overlap_model = OverlapModel::calibrated_flow;
        s.overlap_margin = default_overlap_margin;
    } else {
        s.stiffness = sec.num("stiffness", s.stiffness, positive, "must be > 0");
    }
    s.max_overlap = sec.num("max_overlap", s.max_overlap, [](double x) { return x > 0 && x < 0.3; },
                            "is outside (0, 0.3) d (0.3 d is the overlap that fails a job)");
    // How auto stiffness predicts the peak overlap, and the margin it keeps under max_overlap.
    if (const json* m = sec.find("overlap_model")) {
        const std::string p = sec.path("overlap_model");
        if (!m->is_string()) wrong_type(*m, p, "a string, \"calibrated_flow\", \"calibrated\" or \"impact\"");
        if (!s.auto_stiffness) fail(p, show(*m) + " is given but scene.stiffness is not \"auto\"");
        const std::optional<OverlapModel> model = overlap_model_of(m->get<std::string>());
        if (!model)
            fail(p, show(*m) + " is not an overlap model: use \"calibrated_flow\" (the default), \"calibrated\" or "
                               "\"impact\"");
        s.overlap_model = *model;
        if (*model == OverlapModel::impact) s.overlap_margin = 1.0;
    }
    if (const json* m = sec.find("overlap_margin")) {
        if (!is_calibrated(s.overlap_model))
            fail(sec.path("overlap_margin"), show(*m) + " is given but the overlap model is not calibrated (scene.stiffness "
                                             "\"auto\" with scene.overlap_model \"calibrated_flow\" or \"calibrated\")");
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

namespace {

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

}  // namespace

void parse_run(const json& j, RunParams& r, int& replicas, int& reference_replicas, int* replicas_max) {
    const Section sec(j, "run", {"transient", "production", "sample_interval", "checkpoint_interval", "histogram_bins",
                                 "replicas", "reference_replicas", "target_error", "max_production", "start"});
    int most = replicas;
    parse_replicas(sec, replicas, most);
    if (replicas_max != nullptr) *replicas_max = most;
    reference_replicas = static_cast<int>(sec.integer("reference_replicas", replicas, 1));
    if (const json* v = sec.find("start")) {
        const std::string p = sec.path("start");
        if (!v->is_string()) wrong_type(*v, p, "a string, \"dense\", \"dilated\" or \"kicked\"");
        if (const auto s = start_of(v->get<std::string>())) r.start = *s;
        else fail(p, show(*v) + " is not a start: use \"dense\" (at rest, compressed by the load), \"dilated\" "
                                "(random velocities of the vibration's speed) or \"kicked\" (dense, the vibration "
                                "restarted from phase 0 at the window's start)");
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

namespace {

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

}  // namespace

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

}  // namespace vibroshear::config_parsing
