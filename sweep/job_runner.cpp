#include "sweep/job_runner.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>

namespace vibroshear {

JobPlan plan_job(const Scene& scene, const RunParams& run) {
    JobPlan p;
    p.dt = scene.dt;
    p.transient_steps = std::llround(run.transient / scene.dt);
    p.steps_per_sample = std::max<std::int64_t>(1, std::llround(run.sample_interval / scene.dt));
    const double interval = static_cast<double>(p.steps_per_sample) * scene.dt;
    double window = run.production;
    if (scene.params.frequency > 0.0) {
        const double periods = std::max(1.0, std::round(run.production * scene.params.frequency));
        window = periods / scene.params.frequency;
    }
    p.samples = std::max<std::int64_t>(2, std::llround(window / interval));
    p.window = static_cast<double>(p.samples) * interval;
    p.checkpoint_steps = std::max<std::int64_t>(p.steps_per_sample, std::llround(run.checkpoint_interval / scene.dt));
    return p;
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

std::optional<JobOutcome> run_job(const JobSpec& spec, const std::optional<JobCheckpoint>& resume,
                                  const JobHooks& hooks) {
    using clock = std::chrono::steady_clock;
    const Scene scene = make_scene(spec.scene);
    const JobPlan plan = plan_job(scene, spec.run);
    System system(scene);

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
    }
    const std::int64_t total = plan.total_steps();
    std::size_t next_snapshot = 0;
    const auto production_time = [&](std::int64_t s) {
        return static_cast<double>(s - plan.transient_steps) * plan.dt;
    };
    while (next_snapshot < hooks.snapshot_times.size() && step > plan.transient_steps &&
           hooks.snapshot_times[next_snapshot] < production_time(step))
        ++next_snapshot;

    auto start = clock::now();
    auto elapsed = [&] { return wall + std::chrono::duration<double>(clock::now() - start).count(); };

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

        if (in_production) system.advance(next - step, sums);
        else {
            StepSums discarded;
            system.advance(next - step, discarded);
        }
        step = next;

        const Health h = system.health();
        if (!h.ok(scene)) {
            out.failed = true;
            out.failure = h.problem(scene);
            out.failure_time = system.time();
            for (double v : out.series.max_overlap) out.max_overlap = std::max(out.max_overlap, v);
            out.steps = step;
            out.wall_time = elapsed();
            return out;
        }
        if (in_production && (step - plan.transient_steps) % plan.steps_per_sample == 0 && sums.steps > 0) {
            push_sample(out.series, sums, production_time(step), scene);
            sums = {};
        }
        while (next_snapshot < hooks.snapshot_times.size() &&
               plan.transient_steps + std::llround(hooks.snapshot_times[next_snapshot] / plan.dt) <= step) {
            if (hooks.snapshot) hooks.snapshot(system, production_time(step));
            ++next_snapshot;
        }
        if (hooks.progress) hooks.progress(step, total);
        if (step % plan.checkpoint_steps == 0 && step < total) {
            JobCheckpoint c;
            c.job_id = spec.id;
            c.step = step;
            c.wall_time = elapsed();
            c.partial = sums;
            c.series = out.series;
            c.state = system.save();  // rebuilds the lists: done in every run alike
            if (hooks.checkpoint) hooks.checkpoint(c);
            if (hooks.stop && hooks.stop->load()) return std::nullopt;
        }
    }
    for (double v : out.series.max_overlap) out.max_overlap = std::max(out.max_overlap, v);
    out.steps = step;
    out.wall_time = elapsed();
    return out;
}

}  // namespace vibroshear
