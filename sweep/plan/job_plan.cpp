// The step plan of a job and its cost (see job_plan.hpp).
#include "sweep/plan/job_plan.hpp"

#include <algorithm>
#include <cmath>

namespace vibroshear {

JobPlan plan_job(const Scene& scene, const RunParams& run) {
    JobPlan p;
    p.dt = scene.dt;
    p.transient_steps = std::llround(run.transient / scene.dt);
    p.steps_per_sample = std::max<std::int64_t>(1, std::llround(run.sample_interval / scene.dt));
    const double interval = static_cast<double>(p.steps_per_sample) * scene.dt;
    p.sample_time = interval;
    p.frequency = scene.params.frequency;
    // Whole periods nearest to a length (at least one) when f > 0; whole samples otherwise.
    const auto units_of = [&](double length) -> std::int64_t {
        if (p.frequency > 0.0) return static_cast<std::int64_t>(std::max(1.0, std::round(length * p.frequency)));
        return std::max<std::int64_t>(2, std::llround(length / interval));
    };
    p.base_units = units_of(run.production);
    p.samples = p.samples_of_units(p.base_units);
    p.window = static_cast<double>(p.samples) * interval;
    p.checkpoint_steps = std::max<std::int64_t>(p.steps_per_sample, std::llround(run.checkpoint_interval / scene.dt));
    p.adaptive = run.target_error > 0.0;
    p.max_units = p.base_units;
    if (p.adaptive) {
        p.extension_units = (p.base_units + 3) / 4;  // a quarter of the base window, rounded up
        p.max_units = std::max(p.base_units, units_of(run.max_production));
    }
    p.max_samples = p.samples_of_units(p.max_units);
    return p;
}

std::int64_t JobPlan::samples_of_units(std::int64_t units) const {
    if (!(frequency > 0.0)) return units;
    const double length = static_cast<double>(units) / frequency;
    return std::max<std::int64_t>(2, std::llround(length / sample_time));
}

std::int64_t JobPlan::next_decision(std::int64_t n) const {
    if (n < samples) return samples;
    if (!adaptive || n >= max_samples) return max_samples;
    // Start a little below the extension that n samples reach, then step up to the first
    // decision point beyond n (two unit counts may give the same number of samples).
    const double units_now = frequency > 0.0 ? static_cast<double>(n) * sample_time * frequency
                                             : static_cast<double>(n);
    std::int64_t k = std::max<std::int64_t>(
        0, static_cast<std::int64_t>((units_now - static_cast<double>(base_units)) / static_cast<double>(extension_units)) - 1);
    for (;; ++k) {
        const std::int64_t units = std::min(max_units, base_units + k * extension_units);
        const std::int64_t s = std::min(max_samples, samples_of_units(units));
        if (s > n || units == max_units) return s;
    }
}

double job_cost(const JobSpec& job) {
    const Scene s = make_scene(job.scene);
    return static_cast<double>(plan_job(s, job.run).total_steps()) * job.scene.particles;
}

double job_cost_max(const JobSpec& job) {
    const Scene s = make_scene(job.scene);
    return static_cast<double>(plan_job(s, job.run).max_total_steps()) * job.scene.particles;
}

}  // namespace vibroshear
