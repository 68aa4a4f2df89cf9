// The results file: layout documented in results_schema/README.md and, for
// tools/validate_results.py, in results_schema/results_layout.json.
#include "sweep/io/results_file.hpp"

#include <unistd.h>

#include <algorithm>
#include <ctime>
#include <cmath>
#include <limits>
#include <map>
#include <stdexcept>
#include <string>

#include "sweep/io/h5.hpp"
#include "sweep/io/io_error.hpp"
#include "sweep/plan/grid.hpp"

#include "vibroshear_version.hpp"  // generated: VIBROSHEAR_VERSION, VIBROSHEAR_GIT_COMMIT

namespace vibroshear {

namespace {

constexpr double nan = std::numeric_limits<double>::quiet_NaN();
constexpr const char* units_text = "d = rho_p = V = 1; time d/V; pressure rho_p V^2; force rho_p V^2 d^2";

// Units of the quantities, spelled as in results_schema/README.md.
constexpr const char* none = "1";  // dimensionless numbers, counts, flags, identifiers
constexpr const char* pressure_units = "rho_p V^2";
constexpr const char* time_units = "d/V";
constexpr const char* length_units = "d";
constexpr const char* frequency_units = "V/d";
constexpr const char* velocity_units = "V";
constexpr const char* force_units = "rho_p V^2 d^2";
constexpr const char* power_units = "rho_p V^3 d^2";
constexpr const char* energy_units = "rho_p V^2 d^3";

const h5::EnumType& phase_type() {
    static const h5::EnumType type{
        {{"none", -1}, {"no_weakening", 0}, {"weakening", 1}, {"superlubric", 2}, {"undetermined", 3}}};
    return type;
}

const h5::EnumType& status_type() {
    static const h5::EnumType type{{{"ok", 0}, {"drifting", 1}, {"failed", 2}}};
    return type;
}

void describe(h5::Object& object, const char* units, const char* description) {
    object.write_attribute("units", units);
    object.write_attribute("description", description);
}

bool finished(const JobSummary& job) { return job.status != JobStatus::failed; }

// Writes the one-element-per-row datasets of a table (/jobs, /points), in the order
// they are called.
template <class Row> class TableWriter {
public:
    TableWriter(h5::Group& group, const std::vector<Row>& rows) : group_(group), jobs_(rows) {}

    template <class Get> void real(const char* name, const char* units, const char* description, Get get) {
        std::vector<double> values;
        values.reserve(jobs_.size());
        for (const auto& j : jobs_) values.push_back(static_cast<double>(get(j)));
        h5::Dataset ds = group_.write<double>(name, values);
        describe(ds, units, description);
    }

    template <h5::Element T, class Get>
    void integer(const char* name, const char* units, const char* description, Get get) {
        std::vector<T> values;
        values.reserve(jobs_.size());
        for (const auto& j : jobs_) values.push_back(static_cast<T>(get(j)));
        h5::Dataset ds = group_.write<T>(name, values);
        describe(ds, units, description);
    }

    template <class Get>
    void enumeration(const char* name, const h5::EnumType& type, const char* description, Get get) {
        std::vector<std::int8_t> values;
        values.reserve(jobs_.size());
        for (const auto& j : jobs_) values.push_back(static_cast<std::int8_t>(get(j)));
        h5::Dataset ds = group_.write_enum(name, values, type);
        describe(ds, none, description);
    }

    template <class Get>
    void text(const char* name, h5::StringLayout layout, const char* description, Get get) {
        std::vector<std::string> values;
        values.reserve(jobs_.size());
        for (const auto& j : jobs_) values.push_back(get(j));
        h5::Dataset ds = group_.write_strings(name, values, layout);
        describe(ds, none, description);
    }

private:
    h5::Group& group_;
    const std::vector<Row>& jobs_;
};

// The numerical settings of a job or point (the setting axes of the config vary them).
template <class Row> void write_settings(TableWriter<Row>& w) {
    using R = const Row&;
    w.template integer<std::int64_t>("particles", none, "flowing spheres N", [](R x) { return x.spec.scene.particles; });
    w.template integer<std::int64_t>("wall_nx", none, "wall spheres per row (Lx = nx d)",
                                     [](R x) { return x.spec.scene.wall_nx; });
    w.template integer<std::int64_t>("wall_ny", none, "rows of wall spheres (Ly = ny sqrt(3)/2 d)",
                                     [](R x) { return x.spec.scene.wall_ny; });
    w.real("stiffness", none, "k_n/(p d) configured (with auto_stiffness the least; k_n used: /jobs/k_n)",
           [](R x) { return x.spec.scene.stiffness; });
    w.template integer<std::int8_t>("auto_stiffness", none, "1 when scene.stiffness is auto",
                                    [](R x) { return x.spec.scene.auto_stiffness ? 1 : 0; });
    w.real("dt_fraction", none, "time step as a fraction of the contact time, dt/t_c",
           [](R x) { return x.spec.scene.dt_fraction; });
    w.real("production", time_units, "production window asked for (run.production)",
           [](R x) { return x.spec.run.production; });
}

void write_job_table(h5::Group& g, const std::vector<JobSummary>& jobs) {
    using J = const JobSummary&;
    TableWriter<JobSummary> w(g, jobs);
    w.integer<std::uint64_t>("id", none, "stable identity of the job (hash of its resolved parameters)",
                             [](J j) { return j.spec.id; });
    w.text("id_hex", h5::StringLayout::fixed, "id as 16 hexadecimal digits (name of its series group)",
           [](J j) { return id_hex(j.spec.id); });
    w.real("p", pressure_units, "imposed pressure p/(rho_p V^2)", [](J j) { return j.spec.scene.pressure; });
    w.real("f", frequency_units, "vibration frequency f d/V (0: plane at rest)", [](J j) { return j.spec.scene.frequency; });
    w.real("A", length_units, "vibration amplitude A/d", [](J j) { return j.spec.scene.amplitude; });
    w.integer<std::int8_t>("reference", none, "1 for the f = 0 reference job of its pressure, else 0",
                           [](J j) { return j.spec.reference ? 1 : 0; });
    w.integer<std::int64_t>("replica", none, "which of its state point's independent runs (0 .. run.replicas - 1)",
                            [](J j) { return j.spec.replica; });
    w.integer<std::int64_t>("point", none, "row of its state point in /points", [](J j) { return j.point; });
    w.integer<std::uint64_t>("seed", none, "the job's own seed (initial placement, bootstrap streams)",
                             [](J j) { return j.spec.scene.seed; });
    write_settings(w);
    w.real("u", velocity_units, "velocity amplitude u = 2 pi f A / V", [](J j) { return j.u; });
    w.real("Gamma", none, "vibration intensity Gamma = rho_p d A (2 pi f)^2 / p", [](J j) { return j.Gamma; });
    w.real("mu", none, "macroscopic friction: mean of mu(t) = -Fx_top/(p Lx Ly) over the window",
           [](J j) { return j.mu.value; });
    w.real("mu_err", none,
           "standard error of mu within this run (f > 0: batch means over whole vibration periods where the window "
           "holds 10 batches, see mu_batches; otherwise the stationary block bootstrap); /points/mu_err is the "
           "honest one",
           [](J j) { return j.mu.std_error; });
    w.real("mu_run_err", none, "mu_err widened by the run's own trend where it drifts (the error of a lone run)",
           [](J j) { return j.mu_run.std_error; });
    w.real("mu_ci_low", none,
           "lower end of mu's interval (bootstrap percentile; with period batches mu +- Student's t with mu_batches - 1 "
           "dof)",
           [](J j) { return j.mu.ci_low; });
    w.real("mu_ci_high", none, "upper end of mu's interval", [](J j) { return j.mu.ci_high; });
    w.integer<std::int64_t>("mu_batches", none,
                            "whole-period batches behind mu_err (0: the stationary bootstrap)",
                            [](J j) { return static_cast<std::int64_t>(j.mu.batches); });
    w.real("mu_block_length", "samples", "mean block length of the bootstrap of mu, or the length of a period batch",
           [](J j) { return j.mu.block_length; });
    w.real("mu_naive_err", none, "i.i.d. error of mu, std/sqrt(n), for comparison", [](J j) { return j.mu.naive_error; });
    w.integer<std::int64_t>("samples", none, "samples of the production window", [](J j) { return j.mu.samples; });
    w.real("mu0", none, "mu of the reference point (f = 0, replicas combined) at the same pressure; NaN if none finished",
           [](J j) { return j.mu0; });
    w.real("mu0_err", none, "standard error of mu0", [](J j) { return j.mu0_err; });
    w.real("mu_over_mu0", none, "mu / mu0", [](J j) { return j.mu_ratio.value; });
    w.real("mu_over_mu0_err", none, "standard error of mu/mu0 (first-order propagation)",
           [](J j) { return j.mu_ratio.error; });
    w.real("H_mean", length_units, "mean plane separation H_bar over the window", [](J j) { return j.H.value; });
    w.real("H_err", length_units, "standard error of H_bar (as mu_err: period batches, see H_batches, or the block bootstrap)",
           [](J j) { return j.H.std_error; });
    w.integer<std::int64_t>("H_batches", none, "whole-period batches behind H_err (0: the stationary bootstrap)",
                            [](J j) { return static_cast<std::int64_t>(j.H.batches); });
    w.real("sigma_H_over_H", none, "standard deviation of H(t) over H_bar", [](J j) { return j.sigma_H_over_H.value; });
    w.real("sigma_H_over_H_err", none, "standard error of sigma_H/H_bar (block bootstrap)",
           [](J j) { return j.sigma_H_over_H.std_error; });
    w.real("energy_penalty", none, "energy penalty eps of eq. 1", [](J j) { return j.energy_penalty; });
    w.real("vibration_power", power_units, "measured power the vibrating plane gives the grains, <-Fz_b v_b>",
           [](J j) { return j.vibration_power; });
    w.real("vibration_power_estimate", power_units, "the study's estimate p (2/pi) 2 pi f A Lx Ly",
           [](J j) { return j.vibration_power_estimate; });
    w.real("shear_power", power_units, "power of the shear stress, mu p V Lx Ly", [](J j) { return j.shear_power; });
    w.real("Fz_top", force_units, "mean z force of the grains on the shearing plane", [](J j) { return j.Fz_top; });
    w.real("Fz_bottom", force_units, "mean z force of the grains on the vibrating plane",
           [](J j) { return j.Fz_bottom; });
    w.real("max_overlap", length_units,
           "largest overlap / d reached over the whole run (transient and window; a failed job's up to its failure)",
           [](J j) { return j.max_overlap; });
    w.integer<std::int8_t>("overlap_exceeded", none,
                           "1 when max_overlap passed the scene's bound scene.max_overlap (results near it may carry a "
                           "stiffness error: docs/accuracy.md)",
                           [](J j) { return j.overlap_exceeded ? 1 : 0; });
    w.text("start", h5::StringLayout::variable,
           "how the spheres started (run.start): dense (at rest at the random placement) or dilated (random "
           "velocities of the vibration's speed)",
           [](J j) { return std::string(start_name(j.spec.run.start)); });
    w.integer<std::int8_t>("branch", none,
                           "of a bistable point's replicas: 0 on the dense branch, 1 on the dilated one; -1 when the "
                           "point is not bistable or the job failed",
                           [](J j) { return j.branch; });
    w.real("predicted_overlap", length_units,
           "predicted peak overlap / d at k_n, by scene.overlap_model: calibrated, docs/model.md (10.2) (force "
           "chains, the plane's and the load's impacts in quadrature); impact, (2 + e_n) 2 pi f A sqrt(m/k_n) + "
           "p (sqrt 3/2) / k_n (hertz: (5 m ((2 + e_n) 2 pi f A)^2 / (4 k_h))^(2/5) + (p (sqrt 3/2) / k_h)^(2/3))",
           [](J j) { return j.predicted_overlap; });
    w.real("k_n", "rho_p V^2 d", "normal stiffness used, raised by stiffness auto: linear k_n = scene.stiffness p d; with scene.contact_law "
           "hertz k_h = scene.stiffness^(3/2) p d^(1/2) (units rho_p V^2 d^(1/2))",
           [](J j) { return j.k_n; });
    // The energy account, only when asked (output.energy): NaN for a job without it.
    if (std::any_of(jobs.begin(), jobs.end(), [](J j) { return j.energy.on; })) {
        const auto energy = [](double (*get)(const JobEnergy&)) {
            return [get](J j) { return j.energy.on ? get(j.energy) : std::numeric_limits<double>::quiet_NaN(); };
        };
        w.real("energy_work_bottom", energy_units, "work of the vibrating plane's contact forces on the grains over the window",
               energy([](const JobEnergy& e) { return e.work_bottom; }));
        w.real("energy_work_load", energy_units, "work of the load p Lx Ly on the shearing plane over the window",
               energy([](const JobEnergy& e) { return e.work_load; }));
        w.real("energy_work_shear", energy_units, "work of the drive holding the shearing plane at V along x over the window",
               energy([](const JobEnergy& e) { return e.work_shear; }));
        w.real("energy_work_gravity", energy_units, "work of gravity on the grains and the shearing plane over the window",
               energy([](const JobEnergy& e) { return e.work_gravity; }));
        w.real("energy_in", energy_units, "energy given to grains + shearing plane: the sum of the four works",
               energy([](const JobEnergy& e) { return e.input(); }));
        w.real("energy_dissipated", energy_units, "energy dissipated by the normal dashpots over the window",
               energy([](const JobEnergy& e) { return e.dissipated; }));
        w.real("energy_kinetic_change", energy_units, "change of the kinetic energy (grains, shearing plane along z)",
               energy([](const JobEnergy& e) { return e.kinetic_change; }));
        w.real("energy_elastic_change", energy_units, "change of the elastic energy of the contacts",
               energy([](const JobEnergy& e) { return e.elastic_change; }));
        w.real("energy_balance_error", none,
               "(energy_in - energy_dissipated - kinetic and elastic changes) / max(|energy_in|, energy_dissipated)",
               energy([](const JobEnergy& e) { return e.balance_error(); }));
    }
    w.enumeration("phase", phase_type(),
                  "phase from this run alone (rule in the config, analysis.phase; none if it failed)",
                  [](J j) { return static_cast<int>(j.phase); });
    w.enumeration("phase_predicted", phase_type(), "phase predicted by eqs. 2 and 3",
                  [](J j) { return static_cast<int>(j.predicted); });
    w.enumeration("status", status_type(), "how the job ended", [](J j) { return static_cast<int>(j.status); });
    w.text("status_reason", h5::StringLayout::variable, "why it failed or what drifts; empty when ok",
           [](J j) { return j.status_reason; });
    w.integer<std::int8_t>("steady", none, "1 when the job finished and neither mu nor H drifts over the window",
                           [](J j) { return finished(j) && !j.drift_mu.drifting && !j.drift_H.drifting ? 1 : 0; });
    w.real("drift_mu_sigmas", none, "|trend of mu(t)| over its standard error", [](J j) { return j.drift_mu.sigmas; });
    w.real("drift_H_sigmas", none, "|trend of H(t)| over its standard error", [](J j) { return j.drift_H.sigmas; });
    w.real("mu_drift", none, "change of mu that its linear trend makes over the window",
           [](J j) { return j.drift_mu.change; });
    w.real("H_drift", length_units, "change of H that its linear trend makes over the window",
           [](J j) { return j.drift_H.change; });
    w.real("transient", time_units, "time discarded before the window", [](J j) { return j.transient; });
    w.real("mser_transient", time_units, "part of the window MSER-5 would also discard (diagnostic)",
           [](J j) { return j.mser_transient; });
    w.real("window", time_units, "production window actually run", [](J j) { return j.window; });
    w.text("production_stop", h5::StringLayout::variable,
           "why production stopped: window (run.target_error off), target met, or cap reached: <what was unmet>",
           [](J j) { return j.production_stop; });
    w.integer<std::int64_t>("steps", none, "time steps run in all (transient and production)",
                            [](J j) { return j.steps; });
    w.real("dt", time_units, "time step", [](J j) { return j.dt; });
    w.real("wall_time", "s", "seconds of computing, summed over resumed pieces", [](J j) { return j.wall_time; });
    w.real("H_hist_lo", length_units, "lower edge of the H/d histogram (row of H_histogram)",
           [](J j) { return j.hist_lo; });
    w.real("H_hist_hi", length_units, "upper edge of the H/d histogram", [](J j) { return j.hist_hi; });
}

void write_histogram(h5::Group& g, const std::vector<JobSummary>& jobs, int configured_bins) {
    std::size_t bins = configured_bins > 0 ? static_cast<std::size_t>(configured_bins) : 0;
    for (const auto& j : jobs)
        if (!j.hist_counts.empty()) bins = j.hist_counts.size();
    std::vector<std::int64_t> counts(jobs.size() * bins, 0);
    for (std::size_t i = 0; i < jobs.size(); ++i) {
        const auto& c = jobs[i].hist_counts;
        if (c.empty()) continue;  // a job without samples: no counts
        if (c.size() != bins)
            throw std::runtime_error("results: job " + id_hex(jobs[i].spec.id) + " has " + std::to_string(c.size()) +
                                     " histogram bins, others " + std::to_string(bins));
        std::copy(c.begin(), c.end(), counts.begin() + static_cast<std::ptrdiff_t>(i * bins));
    }
    h5::Dataset ds = g.write<std::int64_t>("H_histogram", counts, {jobs.size(), bins});
    describe(ds, none,
             "counts of H(t)/d per job (row) in equal bins between H_hist_lo and H_hist_hi of that job; "
             "edges H_hist_lo + k (H_hist_hi - H_hist_lo) / bins; all 0 for a job without samples");
    ds.write_attribute("bins", static_cast<std::int64_t>(bins));
    std::vector<std::int64_t> bin_index(bins);
    for (std::size_t b = 0; b < bins; ++b) bin_index[b] = static_cast<std::int64_t>(b);
    h5::Dataset bin = g.write<std::int64_t>("H_bin", bin_index);
    describe(bin, none, "bin index of H_histogram (dimension scale of its second dimension)");
    bin.make_scale("H_bin");
    ds.attach_scale(bin, 1);
}

void write_series(h5::Group& jobs_group, const std::vector<JobSummary>& jobs, const std::vector<JobOutcome>& outcomes) {
    std::map<std::uint64_t, const JobOutcome*> by_id;
    for (const auto& o : outcomes) by_id[o.spec.id] = &o;
    h5::Group series = jobs_group.create_group("series");
    series.write_attribute("description", "sampled time series of each job's production window, by id_hex");
    for (std::size_t i = 0; i < jobs.size(); ++i) {
        const std::string hex = id_hex(jobs[i].spec.id);
        auto found = by_id.find(jobs[i].spec.id);
        if (found == by_id.end()) throw std::runtime_error("results: no outcome for job " + hex + " (its time series)");
        const TimeSeries& s = found->second->series;
        if (unequal_series_field(s) != nullptr)
            throw std::runtime_error("results: time series of job " + hex + " have unequal lengths");
        h5::Group g = series.create_group(hex);
        g.write_attribute("job_index", static_cast<std::int64_t>(i));
        // The fields of sweep/config/job.hpp's series_fields; t is the dimension scale of the others.
        h5::Dataset t = g.write<double>(series_fields[0].name, s.*series_fields[0].member);
        describe(t, series_fields[0].units, series_fields[0].description);
        t.make_scale("t");
        for (std::size_t k = 1; k < series_fields.size(); ++k) {
            const SeriesField& f = series_fields[k];
            h5::Dataset ds = g.write<double>(f.name, s.*f.member);
            describe(ds, f.units, f.description);
            ds.attach_scale(t, 0);
        }
    }
}

std::vector<double> sorted_unique(std::vector<double> v) {
    std::sort(v.begin(), v.end());
    v.erase(std::unique(v.begin(), v.end()), v.end());
    return v;
}

std::size_t index_of(const std::vector<double>& axis, double value) {
    return static_cast<std::size_t>(std::lower_bound(axis.begin(), axis.end(), value) - axis.begin());
}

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
    w.text("start", h5::StringLayout::variable, "how its replicas started (run.start): dense or dilated",
           [](P x) { return std::string(start_name(x.spec.run.start)); });
    w.enumeration("phase", phase_type(),
                  "measured phase from mu's interval (rule in the config, analysis.phase; none: no replica finished)",
                  [](P x) { return static_cast<int>(x.phase); });
    w.enumeration("phase_predicted", phase_type(), "phase predicted by eqs. 2 and 3",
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
           "bracketed (u_high/u_low within grid.refine.ratio), capped (grid.refine.max_points reached first), none "
           "(no crossing among the points: u_low alone when all are below, u_high alone when all are above), open "
           "(wider than the ratio, refinement off or not finished)",
           [](B x) { return x.status; });
    w.integer<std::int64_t>("points", none, "vibrated points at this (p, A) and settings", [](B x) { return x.points; });
    w.integer<std::int64_t>("refined", none, "of them, added by grid.refine", [](B x) { return x.refined; });
    w.integer<std::int64_t>("transitions", none,
                            "changes of side along u among the points whose side is known (1: a single crossing)",
                            [](B x) { return x.transitions; });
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
               "phase predicted by eqs. 2 and 3: 0 no_weakening, 1 weakening, 2 superlubric, -1 no point"),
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

// The row index 0 .. n-1 of a table as its dimension scale `name`, attached to every
// one-dimensional dataset of length n and to the first dimension of the 2-D ones, so that
// netCDF readers (xarray, pandas through it) open the group as one table.
void index_scale(h5::Group& g, const char* name, std::size_t n, const char* description) {
    std::vector<std::int64_t> index(n);
    for (std::size_t i = 0; i < n; ++i) index[i] = static_cast<std::int64_t>(i);
    const std::vector<std::string> members = g.members();
    h5::Dataset scale = g.write<std::int64_t>(name, index);
    describe(scale, none, description);
    scale.make_scale(name);
    for (const std::string& m : members) {
        if (!g.is_dataset(m)) continue;
        h5::Dataset ds = g.open_dataset(m);
        if (ds.is_scale()) continue;
        const auto dims = ds.dims();
        if (!dims.empty() && dims.size() <= 2 && dims[0] == n) ds.attach_scale(scale, 0);
    }
}

void write_summary(h5::Group& g, const SweepConfig& config, const SweepSummary& summary) {
    g.write_attribute("description", "sweep-level results: fit of mu = c/u over the points, job and point counts");
    g.write_attribute("fit_c", summary.fit.c);
    g.write_attribute("fit_c_err", summary.fit.c_err);
    g.write_attribute("fit_points", static_cast<std::int64_t>(summary.fit.points));
    g.write_attribute("fit_chi2_per_dof", summary.fit.chi2_per_dof);
    g.write_attribute("fit_gamma_min", config.analysis.fit_gamma_min);
    g.write_attribute("jobs", static_cast<std::int64_t>(summary.jobs.size()));
    g.write_attribute("finished", static_cast<std::int64_t>(summary.finished));
    g.write_attribute("drifting", static_cast<std::int64_t>(summary.drifting));
    g.write_attribute("failed", static_cast<std::int64_t>(summary.failed));
    g.write_attribute("phase_compared", static_cast<std::int64_t>(summary.phase_compared));
    g.write_attribute("phase_agree", static_cast<std::int64_t>(summary.phase_agree));
    g.write_attribute("phase_undetermined", static_cast<std::int64_t>(summary.undetermined));
    g.write_attribute("points", static_cast<std::int64_t>(summary.points.size()));
    g.write_attribute("replicas", static_cast<std::int64_t>(config.replicas));
    g.write_attribute("reference_replicas", static_cast<std::int64_t>(config.reference_replicas));
    if (config.adaptive()) {  // adaptive sweeps only (run.replicas {min, max}, grid.refine)
        g.write_attribute("replicas_max", static_cast<std::int64_t>(config.replicas_max));
        g.write_attribute("bistable", static_cast<std::int64_t>(summary.bistable));
    }
}

}  // namespace

namespace {

struct Provenance {
    std::string command_line;
    int threads = 0;
    std::string derived_from;
};

Provenance& provenance() {
    static Provenance p;
    return p;
}

// "2026-12-16T17:50:03Z"
std::string utc_now() {
    const std::time_t now = std::time(nullptr);
    std::tm utc{};
    ::gmtime_r(&now, &utc);
    char buf[32];
    std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", &utc);
    return buf;
}

}  // namespace

std::string host_name() {
    char buf[256] = {};
    if (::gethostname(buf, sizeof buf - 1) != 0) return "unknown";
    return buf;
}

void set_provenance_command_line(std::string command_line) { provenance().command_line = std::move(command_line); }
void set_provenance_threads(int threads) { provenance().threads = threads; }
void set_provenance_derived_from(std::string source) { provenance().derived_from = std::move(source); }

void write_results(const std::filesystem::path& path, const SweepConfig& config, const SweepSummary& summary,
                   const std::vector<JobOutcome>& outcomes) {
    h5::File file = h5::File::create(path);
    file.write_attribute("program", "vibroshear");
    file.write_attribute("version", VIBROSHEAR_VERSION);
    file.write_attribute("git_commit", VIBROSHEAR_GIT_COMMIT);
    file.write_attribute("config", config.resolved.dump(2));
    file.write_attribute("units", units_text);
    file.write_attribute("layout_version", static_cast<std::int64_t>(results_layout_version));
    file.write_attribute("created", utc_now());
    file.write_attribute("host", host_name());
    file.write_attribute("command_line", provenance().command_line);
    file.write_attribute("threads", static_cast<std::int64_t>(provenance().threads));
    file.write_attribute("build", VIBROSHEAR_BUILD);
    if (!provenance().derived_from.empty()) file.write_attribute("derived_from", provenance().derived_from);

    h5::Group jobs = file.create_group("jobs");
    jobs.write_attribute("description", "one element per job, in grid order");
    write_job_table(jobs, summary.jobs);
    write_histogram(jobs, summary.jobs, config.run.histogram_bins);
    index_scale(jobs, "job", summary.jobs.size(), "row index of the job (dimension scale of the table)");
    if (config.output.time_series) write_series(jobs, summary.jobs, outcomes);

    h5::Group points = file.create_group("points");
    points.write_attribute("description", "one element per state point (its replicas combined), in grid order");
    write_points_table(points, summary.points);
    index_scale(points, "point", summary.points.size(), "row index of the state point (dimension scale of the table)");

    h5::Group boundaries = file.create_group("boundaries");
    boundaries.write_attribute("description",
                               "one element per (settings, p, A) with vibrated points and phase boundary: the bracket "
                               "of the boundary's first crossing in u");
    write_boundaries_table(boundaries, summary.boundaries);
    index_scale(boundaries, "row", summary.boundaries.size(), "row index (dimension scale of the table)");

    h5::Group diagram = file.create_group("phase_diagram");
    write_phase_diagram(diagram, summary.points);
    h5::Group sum = file.create_group("summary");
    write_summary(sum, config, summary);
    file.flush();
}

h5::File open_results(const std::filesystem::path& path) {
    h5::File file = h5::File::open_read(path);
    if (!file.has_attribute("program") || file.string_attribute("program") != "vibroshear" ||
        !file.has_attribute("layout_version"))
        throw std::runtime_error(path.string() +
                                 " is not a vibroshear results file (root attributes program, layout_version)");
    if (file.attribute<std::int64_t>("layout_version") != results_layout_version)
        throw std::runtime_error(path.string() + ": unsupported results layout (layout_version is not " +
                                 std::to_string(results_layout_version) + ")");
    return file;
}

void write_results_atomically(const std::filesystem::path& path, const SweepConfig& config,
                              const SweepSummary& summary, const std::vector<JobOutcome>& outcomes) {
    // An error writing the file is an I/O error (no space, folder gone...): the temporary
    // file goes, the previous results file stays as it was.
    write_atomically(path, [&](const std::filesystem::path& tmp) {
        try {
            write_results(tmp, config, summary, outcomes);
        } catch (const IoError&) {
            throw;
        } catch (const std::exception& e) {
            throw IoError("cannot write the results file " + tmp.string() + ": " + e.what());
        }
    });
}

nlohmann::json read_results_config(const std::filesystem::path& path) {
    h5::File file = open_results(path);
    try {
        return nlohmann::json::parse(file.string_attribute("config"));
    } catch (const nlohmann::json::parse_error& e) {
        throw std::runtime_error(path.string() + ": attribute config is not valid JSON: " + e.what());
    }
}

}  // namespace vibroshear
