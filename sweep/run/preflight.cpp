// What `vibroshear check` and a sweep's first lines say of the jobs before anything runs
// (see preflight.hpp).
#include "sweep/run/preflight.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <set>
#include <thread>

#include "engine/scene.hpp"
#include "sweep/plan/job_plan.hpp"
#include "sweep/run/sweep.hpp"
#include "sweep/stats/analysis.hpp"

namespace vibroshear {

double scene_cost_factor(const SceneParams& scene) {
    double factor = 1.0;
    if (scene.friction > 0) factor *= 1.54;
    if (scene.dispersity > 0) factor *= 1.92;
    if (scene.contact_law == ContactLaw::hertz) factor *= 0.95;
    return factor;
}

std::string scene_cost_note(const SceneParams& scene) {
    std::vector<std::string> what;
    if (scene.friction > 0) what.push_back("friction");
    if (scene.dispersity > 0) what.push_back("size dispersity");
    if (scene.contact_law == ContactLaw::hertz) what.push_back("Hertz contacts");
    if (what.empty()) return "";
    std::string list = what.front();
    for (std::size_t k = 1; k < what.size(); ++k) list += ", " + what[k];
    char line[160];
    std::snprintf(line, sizeof line, " x %.3g for this scene (%s)", scene_cost_factor(scene), list.c_str());
    return line;
}

HoursEstimate estimate_hours(const std::vector<JobSpec>& jobs, int threads, double ns_per_particle_step,
                             bool ns_is_default_scene) {
    HoursEstimate e;
    e.threads = threads > 0 ? threads : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
    std::vector<double> costs, times;
    double weighted = 0;
    for (const auto& j : jobs) {
        costs.push_back(job_cost(j));
        times.push_back(costs.back() * (ns_is_default_scene ? scene_cost_factor(j.scene) : 1.0));
        e.particle_steps += costs.back();
        weighted += times.back();
    }
    std::vector<std::size_t> order(jobs.size());
    for (std::size_t k = 0; k < order.size(); ++k) order[k] = k;
    sort_in_schedule_order(order, jobs, costs);
    std::vector<double> slot(static_cast<std::size_t>(e.threads), 0.0);
    for (const std::size_t k : order) *std::min_element(slot.begin(), slot.end()) += times[k];
    const double seconds_per_step = ns_per_particle_step * 1e-9;
    e.wall_hours = *std::max_element(slot.begin(), slot.end()) * seconds_per_step / 3600;
    e.core_hours = weighted * seconds_per_step / 3600;
    return e;
}

std::vector<std::string> duplicate_grid_values(const SweepConfig& config) {
    std::vector<std::string> out;
    const auto look = [&out](const Axis& axis, const std::string& path) {
        std::vector<double> seen;
        std::vector<int> times;
        for (const double x : axis.values) {  // in the order given; -0.0 and 0.0 are one value (one job)
            const auto it = std::find(seen.begin(), seen.end(), x);
            if (it == seen.end()) seen.push_back(x), times.push_back(1);
            else ++times[static_cast<std::size_t>(it - seen.begin())];
        }
        for (std::size_t k = 0; k < seen.size(); ++k)
            if (times[k] > 1)
                out.push_back(path + ": " + format_g6(seen[k]) + " is given " + std::to_string(times[k]) +
                              " times; its jobs run once");
    };
    look(config.pressure, "grid.pressure");
    look(config.frequency, "grid.frequency");
    look(config.amplitude, "grid.amplitude");
    look(config.settings.particles, "scene.particles");
    look(config.settings.stiffness, "scene.stiffness");
    look(config.settings.dt_fraction, "scene.dt_fraction");
    look(config.settings.production, "run.production");
    return out;
}

std::string overlap_warning(int count, const std::string& what, double max_overlap) {
    std::string text = "vibroshear: warning: " + std::to_string(count) + " " + what +
                       (count == 1 ? " has" : " have") + " a predicted peak overlap past scene.max_overlap (" + format_g6(max_overlap) +
                       " d): overlaps of that size are not the rigid-grain limit, and beyond 0.3 d a job fails; set "
                       "\"stiffness\": \"auto\" to raise k_n where needed";
    return text;
}

bool overlap_past_bound(const JobSpec& job) {
    const Scene scene = make_scene(job.scene);
    return scene.predicted_overlap > job.scene.max_overlap * (1 + 1e-9);  // auto lands on the bound
}

std::string flow_overlap_note(const std::vector<JobSpec>& jobs) {
    std::string notes;
    for (const FlowMiss& miss : flow_misses) {
        int points = 0;
        double margin = 0, bound = 0;
        for (const auto& j : jobs) {
            const SceneParams& s = j.scene;
            if (j.replica != 0 || !s.auto_stiffness || s.overlap_model != miss.model ||
                s.contact_law != ContactLaw::linear || !(s.overlap_margin < miss.ratio))
                continue;
            const double gamma = vibration_intensity(s.pressure, s.frequency, s.amplitude);
            if (!(gamma >= miss.gamma_low && gamma <= miss.gamma_high)) continue;
            ++points, margin = s.overlap_margin, bound = s.max_overlap;
        }
        if (points == 0) continue;
        char line[800];
        std::snprintf(line, sizeof line,
                      "vibroshear: note: %d state point%s at %g <= Gamma <= %g, where the %s prediction of the peak "
                      "overlap is known to miss (the layer flows under the vibration; on real grids the measured peaks reached up "
                      "to %g times the prediction there, docs/accuracy.md): with overlap_margin %g some of their jobs "
                      "may pass scene.max_overlap (%g d) and end flagged overlap_exceeded; an overlap_margin of %g "
                      "would have held every one measured (a larger k_n: more steps)",
                      points, points == 1 ? " lies" : "s lie", miss.gamma_low, miss.gamma_high,
                      overlap_model_name(miss.model), miss.ratio, margin, bound, miss.ratio);
        if (!notes.empty()) notes += '\n';
        notes += line;
    }
    return notes;
}

FailureForecast forecast_failures(const std::vector<JobSpec>& jobs) {
    FailureForecast f;
    std::set<std::string> said;
    for (const auto& j : jobs) {
        const Scene scene = make_scene(j.scene);
        if (!(scene.predicted_overlap > scene.max_overlap)) continue;
        ++f.jobs;
        char line[300];
        std::snprintf(line, sizeof line,
                      "p=%g f=%g A=%g: predicted peak overlap %.3g d beyond the failure bound %.3g d (stiffness %.4g; "
                      "raise scene.stiffness or set it to \"auto\")",
                      j.scene.pressure, j.scene.frequency, j.scene.amplitude, scene.predicted_overlap,
                      scene.max_overlap, stiffness_setting(scene));
        if (said.insert(line).second) f.points.emplace_back(line);  // replicas: one line per point
    }
    return f;
}

std::vector<std::string> kick_lines(const std::vector<JobSpec>& jobs) {
    std::vector<std::string> lines;
    for (const auto& j : jobs) {
        if (j.run.start != StartKind::kicked || j.replica != 0 || !(j.scene.frequency > 0.0)) continue;
        const Scene scene = make_scene(j.scene);
        const JobPlan plan = plan_job(scene, j.run);
        const double t = static_cast<double>(plan.transient_steps) * plan.dt, phase = scene.omega * t;
        const double cycles = j.scene.frequency * t;
        double fraction = cycles - std::floor(cycles);
        if (fraction > 0.995) fraction = 0.0;  // shown to two places
        const double speed = scene.omega * j.scene.amplitude, before = speed * std::cos(phase);
        const bool none = std::abs(speed - before) < 1e-3 * speed;
        char line[400];
        std::snprintf(line, sizeof line,
                      "p=%g f=%g A=%g: at the window's start (%.4g d/V, phase %.2f of a period) the plane's velocity "
                      "jumps from %.3g to %.3g V, its mean height by %.2g d%s",
                      j.scene.pressure, j.scene.frequency, j.scene.amplitude, t, fraction, before, speed,
                      j.scene.amplitude * std::sin(phase),
                      none ? ": the transient is whole periods, no kick" : "");
        lines.emplace_back(line);
    }
    return lines;
}

std::string sweep_start_text(int grid_jobs, const std::vector<JobSpec>& to_run, int threads) {
    const HoursEstimate e = estimate_hours(to_run, threads, bench_ns_per_particle_step);
    char line[512];
    std::string text = "vibroshear: " + std::to_string(grid_jobs) + (grid_jobs == 1 ? " job" : " jobs");
    const int done = grid_jobs - static_cast<int>(to_run.size());
    if (done > 0) text += " (" + std::to_string(done) + " done in an earlier run, " + std::to_string(to_run.size()) + " to run)";
    std::snprintf(line, sizeof line,
                  " on %d thread%s: an estimated %.3g hours", e.threads, e.threads == 1 ? "" : "s", e.wall_hours);
    text += line;
    if (e.wall_hours < 1.0 / 60) std::snprintf(line, sizeof line, " (%.2g s)", e.wall_hours * 3600);
    else if (e.wall_hours < 1) std::snprintf(line, sizeof line, " (%.2g minutes)", e.wall_hours * 60);
    else line[0] = '\0';
    text += line;
    const std::string note = to_run.empty() ? std::string() : scene_cost_note(to_run.front().scene);
    std::snprintf(line, sizeof line,
                  ", %.3g core-hours, at %.3g ns per particle-step%s (as vibroshear check estimates: the bench's "
                  "default state on a 2-core AMD EPYC virtual machine)\n",
                  e.core_hours, bench_ns_per_particle_step, note.c_str());
    text += line;
    int past = 0;
    double max_overlap = 0;
    for (const auto& j : to_run)
        if (overlap_past_bound(j)) ++past, max_overlap = j.scene.max_overlap;
    if (past > 0) text += overlap_warning(past, past == 1 ? "job to run" : "jobs to run", max_overlap) + "\n";
    if (const std::string flow = flow_overlap_note(to_run); !flow.empty()) text += flow + "\n";
    for (const auto& k : kick_lines(to_run))
        text += (k.ends_with("no kick") ? "vibroshear: warning: kicked: " : "vibroshear: kicked: ") + k + "\n";
    const FailureForecast f = forecast_failures(to_run);
    if (f.jobs > 0) {
        text += "vibroshear: warning: " + std::to_string(f.jobs) + " jobs predicted to fail (" +
                std::to_string(f.points.size()) + " state points):\n";
        for (const auto& p : f.points) text += "vibroshear:   " + p + "\n";
    }
    return text;
}

}  // namespace vibroshear
