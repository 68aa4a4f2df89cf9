// Shards (docs/cluster.md): `vibroshear sweep CONFIG --out SHARD.h5 --shard I/N` runs the
// I-th of N cost-balanced shares of the jobs into its own results file and journal, whose
// config.json is the sweep's config with "shard": "I/N" added, so a shard resumes like any
// sweep and refuses another share; `vibroshear merge` (sweep/cluster/merge.hpp) joins the
// shards' job records into the one results file. This file is the arithmetic of the
// shares: which jobs a shard owns, and the shard key of its config.
#pragma once

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "sweep/config/config.hpp"
#include "sweep/config/job.hpp"

namespace vibroshear {

// Shard I of N, I from 1 to N. count == 0: no sharding.
struct Shard {
    int index = 0, count = 0;
    bool any() const { return count > 0; }
    std::string text() const;  // "I/N"
};
// "I/N" with 1 <= I <= N; std::invalid_argument with the rule otherwise.
Shard parse_shard(const std::string& text);

// The key of the shard spec in a shard's resolved config (journal and results file).
inline constexpr const char* shard_config_key = "shard";
// Removes the shard key from a journal's config and returns its text ("I/N"): empty when
// the config has none (a whole sweep's), "?" when it is not a string (parse_shard refuses it).
std::string take_shard_key(nlohmann::json& config);

// The shard (1..count) of every job of `jobs` (the grid's, in grid order): jobs sorted by
// cost (job_cost: steps x particles) longest first, ties in grid order (within its share
// a sweep then runs the references first: sort_in_schedule_order); each given in turn to the least loaded shard so far, ties to the lowest
// index (greedy longest processing time). Deterministic: a function of the grid alone.
std::vector<int> shard_assignment(const std::vector<JobSpec>& jobs, int count);
// The jobs of one shard, in grid order.
std::vector<JobSpec> shard_jobs(const std::vector<JobSpec>& jobs, const Shard& shard);
// The same for a sweep of `config`: with adaptive replicas or refinement (whose later rounds
// are planned from finished results, sweep/plan/adaptive.hpp) a shard owns whole planning groups
// (a pressure and setting combination: its reference and every point), assigned by their
// part of the grid's cost, longest first to the least loaded shard; otherwise as above.
std::vector<int> shard_assignment(const SweepConfig& config, const std::vector<JobSpec>& jobs, int count);
std::vector<JobSpec> shard_jobs(const SweepConfig& config, const std::vector<JobSpec>& jobs, const Shard& shard);
// The config a shard runs with: `config` with "shard": "I/N" in its resolved JSON.
SweepConfig shard_config(const SweepConfig& config, const Shard& shard);

}  // namespace vibroshear
