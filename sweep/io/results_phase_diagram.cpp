// The results file's /phase_diagram: the state points of /points on the grid p x f x A
// (f > 0), with a leading dimension per setting axis that varies, and mu0 over p
// (layout: results_schema/README.md).
#include "sweep/io/results_tables.hpp"

#include <algorithm>
#include <cstddef>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

#include "sweep/plan/grid.hpp"

namespace vibroshear::results_writing {

namespace {

// The distinct values, sorted.
std::vector<double> sorted_unique(std::vector<double> v) {
    std::sort(v.begin(), v.end());
    v.erase(std::unique(v.begin(), v.end()), v.end());
    return v;
}

// The index of `value` in a sorted axis that holds it.
std::size_t index_of(const std::vector<double>& axis, double value) {
    return static_cast<std::size_t>(std::lower_bound(axis.begin(), axis.end(), value) - axis.begin());
}

// A numerical setting that varies between points (a setting axis of the config): a
// leading dimension of /phase_diagram.
struct SettingDim {
    const char* name;
    const char* units;
    const char* description;
    double (*get)(const JobSpec&);
    std::vector<double> values;
};

std::vector<SettingDim> setting_dims(const std::vector<PointSummary>& points) {
    std::vector<SettingDim> all = {
        {"particles", none, "flowing spheres N (setting axis scene.particles; walls scaled with it)",
         [](const JobSpec& j) { return static_cast<double>(j.scene.particles); }, {}},
        {"stiffness", none, "k_n/(p d) (setting axis scene.stiffness)", [](const JobSpec& j) { return j.scene.stiffness; },
         {}},
        {"dt_fraction", none, "dt/t_c (setting axis scene.dt_fraction)", [](const JobSpec& j) { return j.scene.dt_fraction; },
         {}},
        {"production", time_units, "production window asked for (setting axis run.production)",
         [](const JobSpec& j) { return j.run.production; }, {}},
    };
    std::vector<SettingDim> varying;
    for (SettingDim& d : all) {
        for (const auto& pt : points) d.values.push_back(d.get(pt.spec));
        d.values = sorted_unique(d.values);
        if (d.values.size() > 1) varying.push_back(std::move(d));
    }
    return varying;
}

}  // namespace

void write_phase_diagram(h5::Group& g, const std::vector<PointSummary>& points) {
    std::vector<double> ps, fs, as;
    for (const auto& pt : points) {
        ps.push_back(pt.spec.scene.pressure);
        if (pt.spec.scene.frequency != 0.0) {
            fs.push_back(pt.spec.scene.frequency);
            as.push_back(pt.spec.scene.amplitude);
        }
    }
    ps = sorted_unique(ps);
    fs = sorted_unique(fs);
    as = sorted_unique(as);
    const std::vector<SettingDim> dims = setting_dims(points);
    std::size_t combos = 1;
    for (const SettingDim& d : dims) combos *= d.values.size();
    // The row-major index of a point's settings over the leading dimensions.
    auto combo_of = [&dims](const JobSpec& j) {
        std::size_t k = 0;
        for (const SettingDim& d : dims) k = k * d.values.size() + index_of(d.values, d.get(j));
        return k;
    };
    const std::size_t np = ps.size() * combos, nf = fs.size(), na = as.size(), cells = np * nf * na;

    std::vector<double> mu(cells, nan), mu_err(cells, nan), spread(cells, nan), ratio(cells, nan), ratio_err(cells, nan);
    std::vector<double> gamma(cells, nan), u(cells, nan), eps(cells, nan), h_mean(cells, nan), sigma_h(cells, nan);
    std::vector<std::int8_t> phase(cells, -1), predicted(cells, -1), status(cells, -1), steady(cells, -1);
    std::vector<std::int64_t> row(cells, -1), point_row(cells, -1), replicas(cells, 0);
    std::vector<double> mu0(np, nan), mu0_err(np, nan);
    std::vector<std::int64_t> reference_row(np, -1), reference_point(np, -1);

    for (std::size_t i = 0; i < points.size(); ++i) {
        const PointSummary& pt = points[i];
        const std::size_t ip = combo_of(pt.spec) * ps.size() + index_of(ps, pt.spec.scene.pressure);
        if (pt.spec.scene.frequency == 0.0) {
            if (reference_point[ip] >= 0)
                throw std::runtime_error("results: two f = 0 points at p = " + std::to_string(pt.spec.scene.pressure));
            reference_point[ip] = static_cast<std::int64_t>(i);
            reference_row[ip] = static_cast<std::int64_t>(pt.jobs.front());
            if (pt.n_finished > 0) {
                mu0[ip] = pt.mu.value;
                mu0_err[ip] = pt.mu.std_error;
            }
            continue;
        }
        const std::size_t c =
            (ip * nf + index_of(fs, pt.spec.scene.frequency)) * na + index_of(as, pt.spec.scene.amplitude);
        if (point_row[c] >= 0)
            throw std::runtime_error("results: two points at the same state point, " + id_hex(pt.spec.id));
        point_row[c] = static_cast<std::int64_t>(i);
        row[c] = static_cast<std::int64_t>(pt.jobs.front());
        replicas[c] = pt.n_replicas;
        status[c] = static_cast<std::int8_t>(pt.status);
        predicted[c] = static_cast<std::int8_t>(pt.predicted);
        u[c] = pt.u;
        gamma[c] = pt.Gamma;
        if (pt.n_finished == 0) continue;
        steady[c] = pt.steady ? 1 : 0;
        mu[c] = pt.mu.value;
        mu_err[c] = pt.mu.std_error;
        spread[c] = pt.mu.spread;
        ratio[c] = pt.mu_ratio.value;
        ratio_err[c] = pt.mu_ratio.error;
        eps[c] = pt.energy_penalty;
        h_mean[c] = pt.H.value;
        sigma_h[c] = pt.sigma_H_over_H.value;
        phase[c] = static_cast<std::int8_t>(pt.phase);
    }

    g.write_attribute("description",
                      "the state points of /points on the grid p x f x A (f > 0), replicas combined; NaN or -1 where "
                      "no finished point; reference (f = 0) points give mu0 over p");
    auto scale = [&g](const char* name, const std::vector<double>& v, const char* units, const char* description) {
        h5::Dataset ds = g.write<double>(name, v);
        describe(ds, units, description);
        ds.make_scale(name);
        return ds;
    };
    std::vector<h5::Dataset> leading;
    for (const SettingDim& d : dims) leading.push_back(scale(d.name, d.values, d.units, d.description));
    h5::Dataset sp = scale("p", ps, pressure_units, "distinct pressures of the grid, sorted");
    h5::Dataset sf = scale("f", fs, frequency_units, "distinct non-zero frequencies, sorted");
    h5::Dataset sa = scale("A", as, length_units, "distinct amplitudes of vibrated points, sorted");
    std::vector<hsize_t> shape, p_shape;
    for (const SettingDim& d : dims) shape.push_back(d.values.size());
    shape.push_back(ps.size());
    p_shape = shape;
    shape.push_back(nf);
    shape.push_back(na);
    const unsigned lead = static_cast<unsigned>(dims.size());
    auto grid = [&](h5::Dataset ds, const char* units, const char* description) {
        describe(ds, units, description);
        for (unsigned k = 0; k < lead; ++k) ds.attach_scale(leading[k], k);
        ds.attach_scale(sp, lead);
        ds.attach_scale(sf, lead + 1);
        ds.attach_scale(sa, lead + 2);
        return ds;
    };
    auto flags = [](h5::Dataset ds, std::span<const std::int8_t> values, const char* meanings) {
        ds.write_attribute("flag_values", values);
        ds.write_attribute("flag_meanings", meanings);
    };
    grid(g.write<double>("mu", mu, shape), none, "macroscopic friction (replicas combined)");
    grid(g.write<double>("mu_err", mu_err, shape), none, "standard error of mu (as /points/mu_err)");
    grid(g.write<double>("mu_spread", spread, shape), none, "standard deviation of mu between replicas");
    grid(g.write<double>("mu_over_mu0", ratio, shape), none, "mu / mu0");
    grid(g.write<double>("mu_over_mu0_err", ratio_err, shape), none, "standard error of mu/mu0");
    grid(g.write<double>("H_mean", h_mean, shape), length_units, "mean plane separation H_bar");
    grid(g.write<double>("sigma_H_over_H", sigma_h, shape), none, "standard deviation of H(t) over H_bar");
    grid(g.write<double>("Gamma", gamma, shape), none, "vibration intensity (NaN only where no point)");
    grid(g.write<double>("u", u, shape), velocity_units, "velocity amplitude 2 pi f A / V (NaN only where no point)");
    grid(g.write<double>("energy_penalty", eps, shape), none, "energy penalty eps of eq. 1");
    const std::int8_t phase_flags[] = {-1, 0, 1, 2, 3};
    flags(grid(g.write<std::int8_t>("phase", phase, shape), none,
               "measured phase: 0 no_weakening, 1 weakening, 2 superlubric, 3 undetermined, -1 none (no finished point)"),
          phase_flags, "none no_weakening weakening superlubric undetermined");
    flags(grid(g.write<std::int8_t>("phase_predicted", predicted, shape), none,
               "phase predicted by the study's eqs. 2 and 3 (docs/model.md (3.6), (3.7)): 0 no_weakening, 1 weakening, 2 superlubric, -1 no point"),
          std::span<const std::int8_t>(phase_flags, 4), "none no_weakening weakening superlubric");
    const std::int8_t status_flags[] = {0, 1, 2};
    flags(grid(g.write<std::int8_t>("status", status, shape), none,
               "status of the point: 0 ok, 1 drifting, 2 failed, -1 no point"),
          status_flags, "ok drifting failed");
    grid(g.write<std::int8_t>("steady", steady, shape), none, "1 steady, 0 a replica drifts, -1 no finished point");
    grid(g.write<std::int64_t>("n_replicas", replicas, shape), none, "replicas of the point (0 where no point)");
    grid(g.write<std::int64_t>("point_index", point_row, shape), none, "row of the point in /points, -1 where none");
    grid(g.write<std::int64_t>("job_index", row, shape), none, "row of the point's first replica in /jobs, -1 where none");

    auto over_p = [&](h5::Dataset ds, const char* units, const char* description) {
        describe(ds, units, description);
        for (unsigned k = 0; k < lead; ++k) ds.attach_scale(leading[k], k);
        ds.attach_scale(sp, lead);
    };
    over_p(g.write<double>("mu0", mu0, p_shape), none, "mu of the f = 0 reference point (NaN if none finished or missing)");
    over_p(g.write<double>("mu0_err", mu0_err, p_shape), none, "standard error of mu0");
    over_p(g.write<std::int64_t>("reference_index", reference_row, p_shape), none,
           "row of the reference point's first replica in /jobs, -1 where none");
    over_p(g.write<std::int64_t>("reference_point", reference_point, p_shape), none,
           "row of the reference point in /points, -1 where none");
}

}  // namespace vibroshear::results_writing
