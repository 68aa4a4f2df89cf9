// Exports from a results file.
#pragma once

#include <filesystem>
#include <string>

namespace vibroshear {

// Which table: /jobs (one row per job, that is per replica) or /points (one row per
// state point, its replicas combined).
enum class Table { jobs, points, boundaries };

// The phase-diagram table: one row per job (or per point), columns (at least) p, f, A,
// u, Gamma, mu, mu_err, mu0, phase, in that order first; then the rest of the group's
// one-dimensional datasets (id_hex left out: the column id is 0x + those digits). RFC 4180
// text; numbers exact (shortest round-trip text), uint64 as 0x + 16 hex digits. Next to it
// the sidecar csv_sidecar(csv), JSON: units, dtype and description of every column.
// Both written atomically. A csv path "-" writes the table to standard output (no sidecar).
void export_csv(const std::filesystem::path& results, const std::filesystem::path& csv, Table table = Table::jobs);

// FILE.csv -> FILE.csv.json
std::filesystem::path csv_sidecar(const std::filesystem::path& csv);

// One CSV field, RFC 4180: quoted (quotes doubled) when it holds a comma, a double quote,
// a line break or a space at either end; otherwise as it is.
std::string csv_field(const std::string& text);

}  // namespace vibroshear
