// Exports from a results file.
#pragma once

#include <filesystem>

namespace vibroshear {

// Which table: /jobs (one row per job, that is per replica) or /points (one row per
// state point, its replicas combined).
enum class Table { jobs, points };

// The phase-diagram table: one row per job (or per point), columns (at least) p, f, A,
// u, Gamma, mu, mu_err, mu0, phase, in that order first; then the rest of the group's
// one-dimensional datasets. A csv path "-" writes the table to standard output.
void export_csv(const std::filesystem::path& results, const std::filesystem::path& csv, Table table = Table::jobs);

}  // namespace vibroshear
