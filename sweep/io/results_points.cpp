// The results file's /points (one element per state point, its replicas combined) and
// /boundaries (one per phase boundary bracketed at a (settings, p, A)); layout:
// results_schema/README.md.
#include "sweep/io/results_tables.hpp"

#include <string>

namespace vibroshear::results_writing {

void write_points_table(h5::Group& g, const std::vector<PointSummary>& points) {
    using P = const PointSummary&;
    TableWriter<PointSummary> w(g, points);
    w.real("p", pressure_units, "imposed pressure p/(rho_p V^2)", [](P x) { return x.spec.scene.pressure; });
    w.real("f", frequency_units, "vibration frequency f d/V (0: plane at rest)", [](P x) { return x.spec.scene.frequency; });
    w.real("A", length_units, "vibration amplitude A/d", [](P x) { return x.spec.scene.amplitude; });
    w.integer<std::int8_t>("reference", none, "1 for the f = 0 reference point of its pressure, else 0",
                           [](P x) { return x.spec.reference ? 1 : 0; });
    w.real("u", velocity_units, "velocity amplitude u = 2 pi f A / V", [](P x) { return x.u; });
    w.real("Gamma", none, "vibration intensity Gamma = rho_p d A (2 pi f)^2 / p", [](P x) { return x.Gamma; });
    write_settings(w);
    w.integer<std::int64_t>("n_replicas", none, "jobs (independent runs) of the point", [](P x) { return x.n_replicas; });
    w.integer<std::int64_t>("n_finished", none, "replicas that ran their whole window (ok or drifting)",
                            [](P x) { return x.n_finished; });
    w.integer<std::int64_t>("n_failed", none, "replicas that failed", [](P x) { return x.n_failed; });
    w.real("mu", none, "macroscopic friction: mean of the finished replicas' mu", [](P x) { return x.mu.value; });
    w.real("mu_err", none,
           "standard error of mu: sqrt(max(mu_spread^2, mean within-run error^2) / n_finished); "
           "for one replica its bootstrap error, widened where it drifts",
           [](P x) { return x.mu.std_error; });
    w.real("mu_ci_low", none, "lower end of mu's interval (Student's t with n_finished - 1 dof; one replica: its own)",
           [](P x) { return x.mu.ci_low; });
    w.real("mu_ci_high", none, "upper end of mu's interval", [](P x) { return x.mu.ci_high; });
    w.real("mu_spread", none, "standard deviation of mu between finished replicas (NaN for fewer than 2)",
           [](P x) { return x.mu.spread; });
    w.real("mu_within_err", none, "the replicas' within-run errors alone: sqrt(mean(err^2) / n_finished)",
           [](P x) { return x.mu.within_error; });
    w.real("mu0", none, "mu of the reference point at the same pressure (NaN if none of its replicas finished)",
           [](P x) { return x.mu0; });
    w.real("mu0_err", none, "standard error of mu0", [](P x) { return x.mu0_err; });
    w.real("mu_over_mu0", none, "mu / mu0", [](P x) { return x.mu_ratio.value; });
    w.real("mu_over_mu0_err", none, "standard error of mu/mu0 (first-order propagation)",
           [](P x) { return x.mu_ratio.error; });
    w.real("H_mean", length_units, "mean plane separation H_bar, mean over replicas", [](P x) { return x.H.value; });
    w.real("H_err", length_units, "standard error of H_bar (as mu_err)", [](P x) { return x.H.std_error; });
    w.real("H_spread", length_units, "standard deviation of H_bar between replicas", [](P x) { return x.H.spread; });
    w.real("sigma_H_over_H", none, "standard deviation of H(t) over H_bar, mean over replicas",
           [](P x) { return x.sigma_H_over_H.value; });
    w.real("sigma_H_over_H_err", none, "standard error of sigma_H/H_bar (as mu_err)",
           [](P x) { return x.sigma_H_over_H.std_error; });
    w.real("energy_penalty", none, "energy penalty eps of eq. 1", [](P x) { return x.energy_penalty; });
    w.real("vibration_power", power_units, "measured power the vibrating plane gives the grains, mean over replicas",
           [](P x) { return x.vibration_power; });
    w.real("max_overlap", length_units, "largest overlap / d over every replica, failed ones included",
           [](P x) { return x.max_overlap; });
    w.integer<std::int8_t>("overlap_exceeded", none, "1 when some replica's max_overlap passed scene.max_overlap",
                           [](P x) { return x.overlap_exceeded ? 1 : 0; });
    w.integer<std::int8_t>("decided", none,
                           "1 when the point's phase is determined (or the point is bistable; a reference point: a "
                           "replica finished): adaptive replicas stop there",
                           [](P x) { return x.decided ? 1 : 0; });
    w.integer<std::int8_t>("bistable", none,
                           "1 when the replicas' H_bar fall on two branches (a gap wider than analysis.bistable_gap "
                           "H_bar and analysis.bistable_sigmas errors)",
                           [](P x) { return x.bistable ? 1 : 0; });
    w.integer<std::int64_t>("n_dilated", none, "replicas on the dilated branch (0 unless bistable)",
                            [](P x) { return x.n_dilated; });
    w.real("mu_dense", none, "mean mu of the dense branch's replicas (NaN unless bistable)",
           [](P x) { return x.mu_dense; });
    w.real("mu_dilated", none, "mean mu of the dilated branch's replicas (NaN unless bistable)",
           [](P x) { return x.mu_dilated; });
    w.real("H_dense", length_units, "mean H_bar of the dense branch's replicas (NaN unless bistable)",
           [](P x) { return x.H_dense; });
    w.real("H_dilated", length_units, "mean H_bar of the dilated branch's replicas (NaN unless bistable)",
           [](P x) { return x.H_dilated; });
    w.integer<std::int8_t>("refined", none, "1 when grid.refine added its frequency (not on the grid's axis)",
                           [](P x) { return x.refined ? 1 : 0; });
    w.text("start", h5::StringLayout::variable, "how its replicas started (run.start): dense, dilated or kicked",
           [](P x) { return std::string(start_name(x.spec.run.start)); });
    w.enumeration("phase", phase_type(),
                  "measured phase from mu's interval (rule in the config, analysis.phase; none: no replica finished)",
                  [](P x) { return static_cast<int>(x.phase); });
    w.enumeration("phase_predicted", phase_type(), "phase predicted by the study's eqs. 2 and 3 (docs/model.md (3.6), (3.7))",
                  [](P x) { return static_cast<int>(x.predicted); });
    w.enumeration("status", status_type(), "ok; drifting (a finished replica drifts); failed (none finished)",
                  [](P x) { return static_cast<int>(x.status); });
    w.integer<std::int8_t>("steady", none, "1 when at least one replica finished and none drifts",
                           [](P x) { return x.steady ? 1 : 0; });
    w.integer<std::int64_t>("first_job", none, "row in /jobs of the point's first replica",
                            [](P x) { return x.jobs.front(); });
    w.integer<std::int64_t>("steps", none, "time steps of all replicas", [](P x) { return x.steps; });
    w.real("wall_time", "s", "seconds of computing of all replicas", [](P x) { return x.wall_time; });
}

void write_boundaries_table(h5::Group& g, const std::vector<BoundaryRow>& rows) {
    using B = const BoundaryRow&;
    TableWriter<BoundaryRow> w(g, rows);
    w.real("p", pressure_units, "imposed pressure p/(rho_p V^2)", [](B x) { return x.spec.scene.pressure; });
    w.real("A", length_units, "vibration amplitude A/d", [](B x) { return x.spec.scene.amplitude; });
    write_settings(w);
    w.text("boundary", h5::StringLayout::variable,
           "weakening (no weakening below, weakening or superlubric above) or superlubric (mu's interval above "
           "analysis.superlubric_mu below it, under it above)",
           [](B x) { return std::string(boundary_name(x.boundary)); });
    w.real("u_low", velocity_units, "u of the last point below the boundary's first crossing (NaN: none below)",
           [](B x) { return x.u_low; });
    w.real("u_high", velocity_units, "u of the first point above it (NaN: none above)", [](B x) { return x.u_high; });
    w.real("Gamma_low", none, "Gamma of the point at u_low", [](B x) { return x.Gamma_low; });
    w.real("Gamma_high", none, "Gamma of the point at u_high", [](B x) { return x.Gamma_high; });
    w.real("f_low", frequency_units, "f of the point at u_low", [](B x) { return x.f_low; });
    w.real("f_high", frequency_units, "f of the point at u_high", [](B x) { return x.f_high; });
    w.text("status", h5::StringLayout::variable,
           "bracketed (u_high/u_low within grid.refine.ratio), zone (wider, every point between undetermined at "
           "run.replicas.max, neighbours within the ratio), capped (grid.refine.max_points reached first), none "
           "(no crossing among the points: u_low alone when all are below, u_high alone when all are above), open "
           "(wider than the ratio, refinement off or not finished)",
           [](B x) { return x.status; });
    w.integer<std::int64_t>("points", none, "vibrated points at this (p, A) and settings", [](B x) { return x.points; });
    w.integer<std::int64_t>("refined", none, "of them, added by grid.refine", [](B x) { return x.refined; });
    w.integer<std::int64_t>("transitions", none,
                            "changes of side along u among the points whose side is known (1: a single crossing)",
                            [](B x) { return x.transitions; });
}

}  // namespace vibroshear::results_writing
