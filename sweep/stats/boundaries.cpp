// The phase boundaries of a sweep's points (BoundaryRow, sweep/stats/summary.hpp): each
// point's side against a boundary, and per (settings, p, A) the bracket of its first
// crossing in u with its status.
#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <tuple>

#include "sweep/stats/summary.hpp"

namespace vibroshear {

namespace {

const double nan = std::numeric_limits<double>::quiet_NaN();

// Whether a crossing wider than grid.refine.ratio from row `low` to row `high` of `group`
// (rows by u) is an undetermined zone: every point between them is settled undetermined
// (at run.replicas.max, or none finished) and neighbouring points are at most the ratio
// apart in u, so that no added frequency can narrow the bracket, only more replicas could.
bool undetermined_zone(const SweepConfig& config, const std::vector<PointSummary>& points,
                       const std::vector<std::size_t>& group, std::size_t low, std::size_t high) {
    const auto lo = std::find(group.begin(), group.end(), low);
    const auto hi = std::find(group.begin(), group.end(), high);
    if (lo == group.end() || hi == group.end() || hi - lo < 2) return false;
    for (auto it = lo + 1; it < hi; ++it) {
        const PointSummary& pt = points[*it];
        if (pt.decided || !settled(pt, config)) return false;
    }
    for (auto it = lo; it < hi; ++it)
        if (points[*(it + 1)].u > config.refine.ratio * points[*it].u * (1 + 1e-9)) return false;
    return true;
}

}  // namespace

std::vector<BoundaryRow> find_boundaries(const SweepConfig& config, const std::vector<PointSummary>& points) {
    std::map<std::tuple<decltype(settings_key(JobSpec{})), double, double>, std::vector<std::size_t>> groups;
    std::vector<decltype(groups)::key_type> order;  // groups in the order of their first point
    for (std::size_t row = 0; row < points.size(); ++row) {
        const PointSummary& pt = points[row];
        if (pt.spec.reference || !(pt.spec.scene.frequency > 0)) continue;
        const auto key = std::make_tuple(settings_key(pt.spec), pt.spec.scene.pressure, pt.spec.scene.amplitude);
        auto [it, added] = groups.try_emplace(key);
        if (added) order.push_back(key);
        it->second.push_back(row);
    }
    std::vector<BoundaryRow> out;
    for (const auto& key : order) {
        std::vector<std::size_t> group = groups[key];
        std::stable_sort(group.begin(), group.end(),
                         [&points](std::size_t a, std::size_t b) { return points[a].u < points[b].u; });
        int refined = 0;
        for (const std::size_t row : group) refined += points[row].refined ? 1 : 0;
        for (const Boundary b : {Boundary::weakening, Boundary::superlubric}) {
            BoundaryRow r;
            r.spec = points[group.front()].spec;
            r.boundary = b;
            r.group = group;
            r.points = static_cast<int>(group.size());
            r.refined = refined;
            r.u_low = r.u_high = r.Gamma_low = r.Gamma_high = r.f_low = r.f_high = nan;
            std::vector<std::size_t> known;
            std::vector<Side> sides;
            for (const std::size_t row : group) {
                const Side side = boundary_side(points[row], b, config.analysis.phase);
                if (side == Side::unknown) continue;
                if (!sides.empty() && side != sides.back()) ++r.transitions;
                known.push_back(row);
                sides.push_back(side);
            }
            const auto set_low = [&](std::size_t row) {
                r.low = row;
                r.u_low = points[row].u, r.Gamma_low = points[row].Gamma, r.f_low = points[row].spec.scene.frequency;
            };
            const auto set_high = [&](std::size_t row) {
                r.high = row;
                r.u_high = points[row].u, r.Gamma_high = points[row].Gamma, r.f_high = points[row].spec.scene.frequency;
            };
            std::size_t first = known.size();
            for (std::size_t k = 1; k < known.size(); ++k)
                if (sides[k - 1] == Side::below && sides[k] == Side::above) {
                    first = k;
                    break;
                }
            if (first < known.size()) {
                set_low(known[first - 1]);
                set_high(known[first]);
                if (r.u_high <= config.refine.ratio * r.u_low) r.status = "bracketed";
                else if (undetermined_zone(config, points, group, r.low, r.high)) r.status = "zone";
                else if (config.refine.on() && refined >= config.refine.max_points) r.status = "capped";
                else r.status = "open";
            } else {
                r.status = "none";
                if (!known.empty() && sides.front() == Side::above) set_high(known.front());
                else if (!known.empty()) set_low(known.back());
            }
            out.push_back(std::move(r));
        }
    }
    return out;
}

Side boundary_side(const PointSummary& pt, Boundary boundary, const PhaseRule& rule) {
    if (pt.n_finished == 0 || !std::isfinite(pt.mu.value)) return Side::unknown;
    const Side superlubric = pt.mu.ci_high < rule.superlubric_mu   ? Side::above
                             : pt.mu.ci_low >= rule.superlubric_mu ? Side::below
                                                                   : Side::unknown;
    if (boundary == Boundary::superlubric) return superlubric;
    if (superlubric == Side::above) return Side::above;
    const Ratio r = friction_ratio(pt.mu.value, pt.mu.std_error, pt.mu0, pt.mu0_err);
    if (!(pt.mu0 > 0) || !std::isfinite(r.value) || !std::isfinite(r.error)) return Side::unknown;
    const double margin = rule.weakening_sigmas * r.error;
    if (r.value + margin < rule.weakening_ratio) return Side::above;
    if (r.value - margin >= rule.weakening_ratio && superlubric == Side::below) return Side::below;
    return Side::unknown;
}

}  // namespace vibroshear
