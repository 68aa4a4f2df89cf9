// Shards: the cost-balanced shares of a sweep's jobs (see shards.hpp and docs/cluster.md).
#include "sweep/plan/shards.hpp"

#include <algorithm>
#include <map>
#include <numeric>
#include <stdexcept>

#include "sweep/plan/adaptive.hpp"
#include "sweep/plan/grid.hpp"
#include "sweep/plan/job_plan.hpp"

namespace vibroshear {

std::string take_shard_key(nlohmann::json& config) {
    if (!config.is_object() || !config.contains(shard_config_key)) return {};
    const nlohmann::json& value = config[shard_config_key];
    std::string text = value.is_string() ? value.get<std::string>() : "?";
    config.erase(shard_config_key);
    return text;
}

std::string Shard::text() const { return std::to_string(index) + "/" + std::to_string(count); }

Shard parse_shard(const std::string& text) {
    const auto bad = [&](const std::string& why) {
        return std::invalid_argument("--shard " + text + ": " + why);
    };
    const auto slash = text.find('/');
    if (slash == std::string::npos) throw bad("give it as I/N, the I-th of N shares (I from 1 to N), e.g. 2/3");
    const auto number = [&](const std::string& s) {
        if (s.empty() || s.find_first_not_of("0123456789") != std::string::npos || s.size() > 6)
            throw bad("\"" + s + "\" is not a whole number; give it as I/N, e.g. 2/3");
        return std::stoi(s);
    };
    Shard shard{number(text.substr(0, slash)), number(text.substr(slash + 1))};
    if (shard.count < 1) throw bad("N must be at least 1");
    if (shard.index < 1 || shard.index > shard.count)
        throw bad("I runs from 1 to N (" + std::to_string(shard.count) + ")");
    return shard;
}

std::vector<int> shard_assignment(const std::vector<JobSpec>& jobs, int count) {
    if (count < 1) throw std::invalid_argument("shard_assignment: count < 1");
    std::vector<double> cost(jobs.size());
    std::vector<std::size_t> order(jobs.size());
    for (std::size_t k = 0; k < jobs.size(); ++k) cost[k] = job_cost(jobs[k]);
    std::iota(order.begin(), order.end(), std::size_t{0});
    // Longest first, ties in grid order: the greedy balance of the shares' costs.
    std::stable_sort(order.begin(), order.end(), [&](auto a, auto b) { return cost[a] > cost[b]; });
    std::vector<double> load(static_cast<std::size_t>(count), 0.0);
    std::vector<int> shard(jobs.size(), 0);
    for (std::size_t k : order) {
        const auto least = std::min_element(load.begin(), load.end()) - load.begin();  // first of equals
        load[static_cast<std::size_t>(least)] += cost[k];
        shard[k] = static_cast<int>(least) + 1;
    }
    return shard;
}

std::vector<int> shard_assignment(const SweepConfig& config, const std::vector<JobSpec>& jobs, int count) {
    if (!config.adaptive()) return shard_assignment(jobs, count);
    if (count < 1) throw std::invalid_argument("shard_assignment: count < 1");
    // Whole planning groups (sweep/plan/adaptive.hpp), balanced by the cost of their part of the
    // grid: a group's later rounds depend on its own outcomes only, so each shard plans
    // them alone, as the whole sweep would.
    std::map<PlanGroup, double> cost;
    std::vector<PlanGroup> order;
    for (const JobSpec& j : expand_grid(config)) {
        const PlanGroup g = plan_group(j);
        if (!cost.count(g)) order.push_back(g);
        cost[g] += job_cost(j);
    }
    std::stable_sort(order.begin(), order.end(), [&](const PlanGroup& a, const PlanGroup& b) { return cost[a] > cost[b]; });
    std::vector<double> load(static_cast<std::size_t>(count), 0.0);
    std::map<PlanGroup, int> shard_of;
    for (const PlanGroup& g : order) {
        const auto least = std::min_element(load.begin(), load.end()) - load.begin();  // first of equals
        load[static_cast<std::size_t>(least)] += cost[g];
        shard_of[g] = static_cast<int>(least) + 1;
    }
    std::vector<int> out;
    out.reserve(jobs.size());
    for (const JobSpec& j : jobs) {
        const auto it = shard_of.find(plan_group(j));
        out.push_back(it == shard_of.end() ? 0 : it->second);
    }
    return out;
}

std::vector<JobSpec> shard_jobs(const SweepConfig& config, const std::vector<JobSpec>& jobs, const Shard& shard) {
    const std::vector<int> of = shard_assignment(config, jobs, shard.count);
    std::vector<JobSpec> out;
    for (std::size_t k = 0; k < jobs.size(); ++k)
        if (of[k] == shard.index) out.push_back(jobs[k]);
    return out;
}

std::vector<JobSpec> shard_jobs(const std::vector<JobSpec>& jobs, const Shard& shard) {
    const std::vector<int> of = shard_assignment(jobs, shard.count);
    std::vector<JobSpec> out;
    for (std::size_t k = 0; k < jobs.size(); ++k)
        if (of[k] == shard.index) out.push_back(jobs[k]);
    return out;
}

SweepConfig shard_config(const SweepConfig& config, const Shard& shard) {
    SweepConfig c = config;
    c.resolved[shard_config_key] = shard.text();
    return c;
}

}  // namespace vibroshear
