// The resolved config (to_json: every default filled in, the canonical form that journals
// and results files keep) and the readable diff of two resolved configs.
#include "sweep/config/parse.hpp"

#include <string>
#include <vector>

namespace vibroshear {

using namespace config_parsing;

namespace {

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

}  // namespace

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
