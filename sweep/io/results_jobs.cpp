// The results file's /jobs: one element per job (the job table), the H histogram and
// each job's time series (layout: results_schema/README.md).
#include "sweep/io/results_tables.hpp"

#include <algorithm>
#include <cstddef>
#include <limits>
#include <map>
#include <stdexcept>
#include <string>

#include "sweep/plan/grid.hpp"

namespace vibroshear::results_writing {

namespace {

bool finished(const JobSummary& job) { return job.status != JobStatus::failed; }

}  // namespace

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
           "how the spheres started (run.start): dense (at rest at the random placement), dilated (random "
           "velocities of the vibration's speed) or kicked (dense, the vibration restarted at the window's start)",
           [](J j) { return std::string(start_name(j.spec.run.start)); });
    w.integer<std::int8_t>("branch", none,
                           "of a bistable point's replicas: 0 on the dense branch, 1 on the dilated one; -1 when the "
                           "point is not bistable or the job failed",
                           [](J j) { return j.branch; });
    w.real("predicted_overlap", length_units,
           "predicted peak overlap / d at k_n: the calibrated prediction (force chains, the plane's and the load's "
           "impacts in quadrature) of the job's scene.overlap_model, docs/model.md (10.2b) for calibrated_flow, "
           "(10.2) for calibrated; a job with a fixed stiffness or the impact rule gets calibrated_flow's",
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
        w.real("energy_dissipated", energy_units, "energy dissipated over the window: the normal dashpots (and the tangential forces) at velocity Verlet's displacements",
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
    w.enumeration("phase_predicted", phase_type(), "phase predicted by the study's eqs. 2 and 3 (docs/model.md (3.6), (3.7))",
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

}  // namespace vibroshear::results_writing
