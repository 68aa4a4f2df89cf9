// The adaptive plan: a sweep's jobs round by round, group by group, from finished outcomes
// (see adaptive.hpp).
#include "sweep/plan/adaptive.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <set>
#include <tuple>

#include "sweep/plan/grid.hpp"
#include "sweep/stats/analysis.hpp"

namespace vibroshear {

namespace {

// The job `like` (a job of the same group: scene and run with its settings) at frequency f,
// amplitude A, as replica `replica` of its point, with its identity and seed.
JobSpec make_job(const SweepConfig& config, const JobSpec& like, double f, double A, int replica) {
    JobSpec j = like;
    j.scene.frequency = f;
    j.scene.amplitude = A;
    j.reference = false;
    j.replica = replica;
    j.id = job_identity(j.scene, j.run, config.seed, replica);
    j.scene.seed = job_seed(config.seed, j.id);
    return j;
}

// The order of the grid (expand_grid): settings combination, pressure, reference first,
// frequency, amplitude, replica.
struct GridOrder {
    std::vector<Settings> combinations;
    std::size_t combination(const JobSpec& j) const {
        for (std::size_t c = 0; c < combinations.size(); ++c) {
            const Settings& s = combinations[c];
            if (s.particles == j.scene.particles && s.wall_nx == j.scene.wall_nx && s.wall_ny == j.scene.wall_ny &&
                s.stiffness == j.scene.stiffness && s.dt_fraction == j.scene.dt_fraction &&
                s.production == j.run.production)
                return c;
        }
        return combinations.size();
    }
    auto key(const JobSpec& j) const {
        return std::make_tuple(combination(j), j.scene.pressure, !j.reference, j.scene.frequency, j.scene.amplitude,
                               j.replica);
    }
};

}  // namespace

PlanGroup plan_group(const JobSpec& j) {
    return {j.scene.particles, j.scene.wall_nx,      j.scene.wall_ny,  j.scene.stiffness,
            j.scene.auto_stiffness, j.scene.dt_fraction, j.run.production, j.scene.pressure};
}

std::vector<JobSpec> next_round(const SweepConfig& config, const std::vector<JobSpec>& jobs,
                                const SweepSummary& summary) {
    std::vector<JobSpec> add;
    // 1. Replicas where the phase is undetermined.
    if (config.replicas_max > config.replicas) {
        for (const PointSummary& pt : summary.points) {
            if (pt.spec.reference || settled(pt, config)) continue;
            const int last = summary.jobs[pt.jobs.back()].spec.replica;
            const int more = std::min(config.replicas, config.replicas_max - pt.n_replicas);
            for (int k = 1; k <= more; ++k)
                add.push_back(make_job(config, pt.spec, pt.spec.scene.frequency, pt.spec.scene.amplitude, last + k));
        }
    }
    // 2. A frequency in each open bracket whose points are settled.
    if (config.refine.on()) {
        std::set<std::tuple<double, double>> taken;  // (A, f) already planned in the group
        for (const JobSpec& j : jobs) taken.emplace(j.scene.amplitude, j.scene.frequency);
        std::map<double, int> added;                 // frequencies added this round per amplitude
        for (const double A : config.amplitude.values) {
            for (const Boundary b : config.refine.boundaries) {
                for (const BoundaryRow& r : summary.boundaries) {
                    if (r.boundary != b || r.spec.scene.amplitude != A || r.status != "open") continue;
                    if (r.refined + added[A] >= config.refine.max_points) continue;
                    const auto lo = std::find(r.group.begin(), r.group.end(), r.low);
                    const auto hi = std::find(r.group.begin(), r.group.end(), r.high);
                    if (lo == r.group.end() || hi == r.group.end() || hi <= lo) continue;
                    bool ready = true;
                    for (auto it = lo; it <= hi; ++it) ready = ready && settled(summary.points[*it], config);
                    if (!ready) continue;
                    // The widest gap in log u between neighbours inside the bracket.
                    double best = 0, u_new = 0;
                    for (auto it = lo; it < hi; ++it) {
                        const double ua = summary.points[*it].u, ub = summary.points[*(it + 1)].u;
                        const double gap = std::log(ub / ua);
                        if (gap > best) best = gap, u_new = std::sqrt(ua * ub);
                    }
                    if (!(best > 0)) continue;
                    const double f = u_new / (2.0 * std::numbers::pi * A);
                    if (!taken.emplace(A, f).second) continue;
                    ++added[A];
                    for (int k = 0; k < config.replicas; ++k) add.push_back(make_job(config, r.spec, f, A, k));
                }
            }
        }
    }
    return add;
}

SweepPlan plan_sweep(const SweepConfig& config, const std::map<std::uint64_t, JobOutcome>& finished,
                     JobSummaryCache* cache) {
    SweepPlan plan;
    std::vector<JobSpec> grid = expand_grid(config);
    const auto all_finished = [&finished](const std::vector<JobSpec>& jobs) {
        return std::all_of(jobs.begin(), jobs.end(), [&finished](const JobSpec& j) { return finished.count(j.id) > 0; });
    };
    if (!config.adaptive()) {
        plan.complete = all_finished(grid);
        plan.jobs = std::move(grid);
        return plan;
    }
    std::map<PlanGroup, std::vector<JobSpec>> groups;
    for (const JobSpec& j : grid) groups[plan_group(j)].push_back(j);
    plan.complete = true;
    for (auto& [key, jobs] : groups) {
        int rounds = 0;
        for (;;) {
            if (!all_finished(jobs)) {
                plan.complete = false;
                break;
            }
            std::vector<JobOutcome> outcomes;
            outcomes.reserve(jobs.size());
            for (const JobSpec& j : jobs) outcomes.push_back(finished.at(j.id));
            const SweepSummary summary = summarise(config, outcomes, cache);
            std::vector<JobSpec> add = next_round(config, jobs, summary);
            if (add.empty()) break;
            jobs.insert(jobs.end(), add.begin(), add.end());
            ++rounds;
        }
        plan.rounds = std::max(plan.rounds, rounds);
        plan.jobs.insert(plan.jobs.end(), jobs.begin(), jobs.end());
    }
    GridOrder order{setting_combinations(config)};
    std::stable_sort(plan.jobs.begin(), plan.jobs.end(),
                     [&order](const JobSpec& a, const JobSpec& b) { return order.key(a) < order.key(b); });
    return plan;
}

}  // namespace vibroshear
