// The jobs of a sweep whose jobs depend on finished results: adaptive replicas
// (run.replicas {"min": a, "max": b}) and boundary refinement (grid.refine).
//
// The sweep is planned group by group, a group being one combination of the setting axes
// at one pressure (its f = 0 reference and every vibrated point: everything a point's
// phase depends on). A group starts as its part of the grid (expand_grid: every point at
// run.replicas.min replicas, the reference at run.reference_replicas). Whenever all of a
// group's planned jobs are finished, its next round is planned from their outcomes alone
// (summarise over the group), in this fixed order:
//   1. replicas: every vibrated point that is not decided (PointSummary::decided), has a
//      finished replica and fewer than run.replicas.max, gets run.replicas.min more
//      (at most up to the max), replica indices following its last;
//   2. refinement (grid.refine): for each (p, A) of the group, in the order of the grid's
//      amplitudes, and each boundary named, in the order named: an open bracket
//      (BoundaryRow status "open") whose points from its low to its high end are all
//      settled (decided, at the replica cap, or none finished) and whose (p, A) has had
//      fewer than max_points frequencies added gets one new frequency, at the geometric
//      mean u of the widest gap in log u between neighbouring points inside the bracket,
//      with run.replicas.min replicas. A zone (status "zone": the points between are all
//      undetermined at run.replicas.max, neighbours within the ratio) is not refined.
// A round that adds nothing ends the group. What runs next is thereby a function of the
// finished outcomes only: another thread count, a resumed sweep, MPI and shards (which
// own whole groups: sweep/plan/shards.hpp) plan the same jobs and write the same file.
#pragma once

#include <cstdint>
#include <map>
#include <vector>

#include "sweep/config/config.hpp"
#include "sweep/config/job.hpp"
#include "sweep/stats/summary.hpp"

namespace vibroshear {

struct SweepPlan {
    std::vector<JobSpec> jobs;  // every job planned so far, in grid order (expand_grid's key)
    int rounds = 0;             // the most rounds any group has had after its grid part
    bool complete = false;      // every planned job finished and no group adds more
};

// The plan as far as `finished` (outcomes by job id) determines it. Without adaptive
// replicas or refinement: expand_grid(config), complete when all of it is finished.
// With a cache, each job's statistics are computed once across calls (one cache per config).
SweepPlan plan_sweep(const SweepConfig& config, const std::map<std::uint64_t, JobOutcome>& finished,
                     JobSummaryCache* cache = nullptr);

// The next round of one group (all of whose `jobs` are finished, summarised in `summary`).
std::vector<JobSpec> next_round(const SweepConfig& config, const std::vector<JobSpec>& jobs,
                                const SweepSummary& summary);

// The key that groups jobs for planning (and shards): the job's settings and pressure.
struct PlanGroup {
    int particles = 0, wall_nx = 0, wall_ny = 0;
    double stiffness = 0;
    bool auto_stiffness = false;
    double dt_fraction = 0, production = 0, pressure = 0;
    auto operator<=>(const PlanGroup&) const = default;
};
PlanGroup plan_group(const JobSpec& job);

}  // namespace vibroshear
