// Grid expansion: the config's axes into jobs with stable identities and seeds.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "sweep/config.hpp"
#include "sweep/job.hpp"

namespace vibroshear {

// Expands the grid: every (p, f, A) with f > 0, plus one f = 0 reference job per
// pressure (added once, however many amplitudes; its amplitude is 0). A frequency
// axis value of 0 yields the reference job only. Jobs are ordered by pressure, then
// frequency, then amplitude, the reference job first within its pressure. Duplicate
// state points are merged.
std::vector<JobSpec> expand_grid(const SweepConfig& config);

// Stable identity of a job: a 64-bit FNV-1a hash of the canonical text of every
// resolved parameter that changes its result (scene, state point, run lengths,
// sweep seed). Equal parameters give equal ids on every machine and run.
std::uint64_t job_identity(const SceneParams& scene, const RunParams& run, std::uint64_t sweep_seed);

// The canonical text hashed by job_identity (also useful in error messages).
std::string job_canonical_text(const SceneParams& scene, const RunParams& run, std::uint64_t sweep_seed);

// The per-job seed: mix64(sweep_seed ^ mix64(job_id)) (mix64: engine/random.hpp).
std::uint64_t job_seed(std::uint64_t sweep_seed, std::uint64_t job_id);

// 64-bit FNV-1a of a text (offset basis 14695981039346656037, prime 1099511628211).
std::uint64_t fnv1a64(std::string_view text);

// Hex form of an id, 16 digits, as used in file names and the results file.
std::string id_hex(std::uint64_t id);

}  // namespace vibroshear
