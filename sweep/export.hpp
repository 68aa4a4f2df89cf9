// Exports from a results file.
#pragma once

#include <filesystem>

namespace vibroshear {

// The phase-diagram table: one row per job, columns (at least) p, f, A, u, Gamma,
// mu, mu_err, mu0, phase, in that order first; then the rest of /jobs.
void export_csv(const std::filesystem::path& results, const std::filesystem::path& csv);

}  // namespace vibroshear
