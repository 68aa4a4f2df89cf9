// Grid expansion: the config's axes into jobs with stable identities and seeds.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "sweep/config/config.hpp"
#include "sweep/config/job.hpp"

namespace vibroshear {

// Expands the grid: every (p, f, A) with f > 0, plus one f = 0 reference job per
// pressure (added once, however many amplitudes; its amplitude is 0). A frequency
// axis value of 0 yields the reference job only. Duplicate state points are merged.
// Each state point gives config.replicas jobs (a reference point config.reference_replicas;
// replica 0 .. R-1), each with its own
// identity and seed, hence its own initial placement. Jobs are ordered by pressure,
// then frequency, then amplitude, the reference point first within its pressure, the
// replicas of a state point next to each other in replica order. With setting axes
// (SettingAxes) the whole grid is expanded for every combination of the settings, the
// combinations outermost (setting_combinations' order).
std::vector<JobSpec> expand_grid(const SweepConfig& config);

// Stable identity of a job: a 64-bit FNV-1a hash of the canonical text of every
// resolved parameter that changes its result (scene, state point, run lengths,
// sweep seed, replica). Equal parameters give equal ids on every machine and run.
// Replica 0 has the identity a job had before replicas existed, so adding replicas to
// a sweep keeps its first run of every state point.
std::uint64_t job_identity(const SceneParams& scene, const RunParams& run, std::uint64_t sweep_seed,
                           int replica = 0);

// The canonical text hashed by job_identity (also useful in error messages): for
// replica k > 0 it ends with the line "replica=k".
std::string job_canonical_text(const SceneParams& scene, const RunParams& run, std::uint64_t sweep_seed,
                               int replica = 0);

// The per-job seed: mix64(sweep_seed ^ mix64(job_id)) (mix64: engine/random.hpp).
std::uint64_t job_seed(std::uint64_t sweep_seed, std::uint64_t job_id);

// 64-bit FNV-1a of a text (offset basis 14695981039346656037, prime 1099511628211).
std::uint64_t fnv1a64(std::string_view text);

// Hex form of an id, 16 digits, as used in file names and the results file.
std::string id_hex(std::uint64_t id);

}  // namespace vibroshear
