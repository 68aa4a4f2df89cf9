// One job: the transient, the production window in samples, checkpoints at fixed steps,
// adaptive production (see job_runner.hpp).
#include "sweep/run/job_runner.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>

#include "engine/random.hpp"
#include "sweep/stats/analysis.hpp"
#include "sweep/stats/statistics.hpp"

namespace vibroshear {

double mean_error(std::span<const double> x) {
    if (x.size() < 2) return std::numeric_limits<double>::infinity();
    const double sd = standard_deviation(x);
    return std::sqrt(2.0 * integrated_autocorrelation_time(x) * sd * sd / static_cast<double>(x.size()));
}

std::string unmet_targets(const TimeSeries& s, double target_error) {
    std::string unmet;
    char buf[200];
    const auto add = [&unmet, &buf] { unmet += (unmet.empty() ? "" : "; ") + std::string(buf); };
    const DriftCheck mu_drift = check_drift(s.t, s.mu, adaptive_drift_sigmas);
    const DriftCheck H_drift = check_drift(s.t, s.H, adaptive_drift_sigmas);
    if (mu_drift.drifting) std::snprintf(buf, sizeof buf, "mu drifts (%.1f sigma)", mu_drift.sigmas), add();
    if (H_drift.drifting) std::snprintf(buf, sizeof buf, "H drifts (%.1f sigma)", H_drift.sigmas), add();
    const double m = s.mu.empty() ? 0.0 : mean(s.mu);
    const double error = mean_error(s.mu);
    const double goal = target_error * std::max(std::abs(m), 0.01);
    if (!(error <= goal)) {
        std::snprintf(buf, sizeof buf, "error of mean mu %.3g > %.3g (target_error %.3g x max(|mu| %.3g, 0.01))", error,
                      goal, target_error, std::abs(m));
        add();
    }
    return unmet;
}

namespace {

void push_sample(TimeSeries& s, const StepSums& sums, double t, const Scene& scene) {
    const double n = static_cast<double>(sums.steps);
    s.t.push_back(t);
    s.H.push_back(sums.H / n);
    s.mu.push_back(-sums.Fx_top / n / scene.load);
    s.Fz_top.push_back(sums.Fz_top / n);
    s.Fz_bottom.push_back(sums.Fz_bottom / n);
    s.power.push_back(sums.power / n);
    s.max_overlap.push_back(sums.max_overlap);
}

}  // namespace

void start_dilated(System& system, std::uint64_t seed) {
    const SceneParams& sc = system.scene().params;
    const double speed = sc.frequency > 0.0 ? velocity_amplitude(sc.frequency, sc.amplitude) : sc.shear_speed;
    SystemState state = system.save();
    Random random(derive_seed(seed, dilated_start_stream));
    // Irwin-Hall: the sum of 12 uniforms less 6 has mean 0 and variance 1, from additions
    // alone (the same bits on every machine, unlike a transcendental Box-Muller).
    const auto normal = [&random] {
        double sum = 0.0;
        for (int k = 0; k < 12; ++k) sum += random.uniform();
        return sum - 6.0;
    };
    const std::size_t n = state.vx.size();
    double mx = 0, my = 0, mz = 0;
    for (std::size_t i = 0; i < n; ++i) {
        state.vx[i] = speed * normal();
        state.vy[i] = speed * normal();
        state.vz[i] = speed * normal();
        mx += state.vx[i];
        my += state.vy[i];
        mz += state.vz[i];
    }
    // No net momentum: the gas's centre of mass starts at rest (equal masses, or nearly).
    mx /= static_cast<double>(n), my /= static_cast<double>(n), mz /= static_cast<double>(n);
    for (std::size_t i = 0; i < n; ++i) {
        state.vx[i] -= mx;
        state.vy[i] -= my;
        state.vz[i] -= mz;
    }
    system.restore(state);
}

std::optional<JobOutcome> run_job(const JobSpec& spec, const std::optional<JobCheckpoint>& resume,
                                  const JobHooks& hooks) {
    using clock = std::chrono::steady_clock;
    Scene scene = make_scene(spec.scene);
    const JobPlan plan = plan_job(scene, spec.run);
    // The kicked start restarts the vibration at the window's start (an engine time: the
    // same on resume).
    if (spec.run.start == StartKind::kicked && scene.omega > 0.0)
        scene.vibration_restart = static_cast<double>(plan.transient_steps) * plan.dt;
    System system(scene);
    if (!resume && spec.run.start == StartKind::dilated) start_dilated(system, spec.scene.seed);

    JobOutcome out;
    out.spec = spec;
    out.dt = plan.dt;
    out.transient_steps = plan.transient_steps;
    out.window = plan.window;

    std::int64_t step = 0;
    StepSums sums;
    double wall = 0.0;
    if (resume) {
        system.restore(resume->state);
        step = resume->step;
        sums = resume->partial;
        out.series = resume->series;
        wall = resume->wall_time;
        out.max_overlap = resume->max_overlap;
    }
    // The samples planned so far: the base window, or the end of the extension a resumed
    // adaptive job is in (a checkpoint at a decision point was written after deciding to go on).
    std::int64_t planned = plan.samples;
    if (plan.adaptive) planned = plan.next_decision(static_cast<std::int64_t>(out.series.size()));
    std::int64_t total = plan.transient_steps + planned * plan.steps_per_sample;
    std::size_t next_snapshot = 0;
    const auto production_time = [&](std::int64_t s) {
        return static_cast<double>(s - plan.transient_steps) * plan.dt;
    };
    while (next_snapshot < hooks.snapshot_times.size() && step > plan.transient_steps &&
           hooks.snapshot_times[next_snapshot] < production_time(step))
        ++next_snapshot;

    auto start = clock::now();
    const auto seconds_since = [](clock::time_point t) { return std::chrono::duration<double>(clock::now() - t).count(); };
    auto elapsed = [&] { return wall + seconds_since(start); };
    // The energy account over the production window (a checkpoint carries it on).
    const auto take_energy = [&] {
        if (!system.energy_account_on()) return;
        const EnergyAccount e = system.energy_account();
        out.energy = {true, e.work_bottom, e.work_load, e.work_shear, e.work_gravity, e.dissipated,
                      e.kinetic_end - e.kinetic_start, e.elastic_end - e.elastic_start};
    };

    while (step < total) {
        // Advance to the next event: a sample boundary (also paced through the transient,
        // for health checks), a checkpoint step or the start of production.
        const bool in_production = step >= plan.transient_steps;
        std::int64_t next;
        if (in_production) {
            const std::int64_t k = (step - plan.transient_steps) / plan.steps_per_sample + 1;
            next = plan.transient_steps + k * plan.steps_per_sample;
        } else {
            next = std::min(plan.transient_steps, (step / plan.steps_per_sample + 1) * plan.steps_per_sample);
        }
        const std::int64_t next_checkpoint = (step / plan.checkpoint_steps + 1) * plan.checkpoint_steps;
        next = std::min({next, next_checkpoint, total});
        if (next_snapshot < hooks.snapshot_times.size()) {
            const std::int64_t at = plan.transient_steps + std::llround(hooks.snapshot_times[next_snapshot] / plan.dt);
            if (at > step) next = std::min(next, at);
        }

        const auto engine_start = clock::now();
        if (in_production) {
            if (hooks.energy && !system.energy_account_on()) system.start_energy_account();
            system.advance(next - step, sums);
            out.max_overlap = std::max(out.max_overlap, sums.max_overlap);
        } else {
            StepSums discarded;
            system.advance(next - step, discarded);
            out.max_overlap = std::max(out.max_overlap, discarded.max_overlap);
        }
        if (hooks.timing) hooks.timing->engine += seconds_since(engine_start);
        step = next;

        const Health h = system.health();
        if (!h.ok(scene)) {
            out.failed = true;
            out.failure = h.problem(scene);
            out.failure_time = system.time();
            if (std::isfinite(h.max_overlap)) out.max_overlap = std::max(out.max_overlap, h.max_overlap);
            out.steps = step;
            out.wall_time = elapsed();
            take_energy();
            return out;
        }
        if (in_production && (step - plan.transient_steps) % plan.steps_per_sample == 0 && sums.steps > 0) {
            push_sample(out.series, sums, production_time(step), scene);
            sums = {};
            if (plan.adaptive && static_cast<std::int64_t>(out.series.size()) == planned) {
                const std::string unmet = unmet_targets(out.series, spec.run.target_error);
                if (unmet.empty()) out.production_stop = "target met";
                else if (planned >= plan.max_samples) out.production_stop = "cap reached: " + unmet;
                else {
                    planned = plan.next_decision(planned);
                    total = plan.transient_steps + planned * plan.steps_per_sample;
                }
            }
        }
        while (next_snapshot < hooks.snapshot_times.size() &&
               plan.transient_steps + std::llround(hooks.snapshot_times[next_snapshot] / plan.dt) <= step) {
            if (hooks.snapshot) hooks.snapshot(system, hooks.snapshot_times[next_snapshot], production_time(step));
            ++next_snapshot;
        }
        if (hooks.progress) hooks.progress(step, total);
        if (step % plan.checkpoint_steps == 0 && step < total) {
            const auto checkpoint_start = clock::now();
            JobCheckpoint c;
            c.job_id = spec.id;
            c.step = step;
            c.wall_time = elapsed();
            c.max_overlap = out.max_overlap;
            c.partial = sums;
            c.series = out.series;
            c.state = system.save();  // leaves the system as it is: results do not depend on checkpoint_interval
            if (hooks.checkpoint) hooks.checkpoint(c);
            if (hooks.timing) hooks.timing->checkpoints += seconds_since(checkpoint_start);
            if (hooks.stop && hooks.stop->load()) return std::nullopt;
        }
    }
    out.steps = step;
    out.wall_time = elapsed();
    take_energy();
    if (!plan.adaptive) out.production_stop = "window";
    out.window = static_cast<double>(planned) * (static_cast<double>(plan.steps_per_sample) * plan.dt);
    return out;
}

}  // namespace vibroshear
