// CSV export, read from the results file's /jobs (not from the program's structs),
// so any results file can be exported, whichever run wrote it.
#include "sweep/export.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <stdexcept>
#include <string>
#include <vector>

#include "sweep/h5.hpp"
#include "sweep/results_file.hpp"

namespace vibroshear {

namespace {

// The table's first columns, in this order; the other scalar /jobs datasets follow.
const std::vector<std::string> leading_columns = {"p", "f", "A", "u", "Gamma", "mu", "mu_err", "mu0", "phase"};

std::string format_double(double x) {
    if (std::isnan(x)) return "nan";
    char buffer[40];
    std::snprintf(buffer, sizeof buffer, "%.10g", x);
    return buffer;
}

std::string quote_if_needed(const std::string& s) {
    if (s.find_first_of(",\"\r\n") == std::string::npos) return s;
    std::string out = "\"";
    for (char c : s) {
        if (c == '"') out += '"';
        out += c;
    }
    return out + "\"";
}

// One column's cells as text.
std::vector<std::string> cells(const h5::Dataset& ds) {
    std::vector<std::string> out;
    switch (ds.type_class()) {
    case H5T_FLOAT:
        for (double x : ds.read<double>()) out.push_back(format_double(x));
        break;
    case H5T_INTEGER:
        if (ds.is_unsigned())
            for (std::uint64_t x : ds.read<std::uint64_t>()) out.push_back(std::to_string(x));
        else
            for (std::int64_t x : ds.read<std::int64_t>()) out.push_back(std::to_string(x));
        break;
    case H5T_ENUM: {
        const h5::EnumType type = ds.enum_type();
        for (std::int64_t x : ds.read_enum()) {
            const std::string_view name = type.name_of(x);
            out.push_back(name.empty() ? std::to_string(x) : std::string(name));
        }
        break;
    }
    case H5T_STRING:
        for (const auto& s : ds.read_strings()) out.push_back(quote_if_needed(s));
        break;
    default:
        throw std::runtime_error(ds.where() + ": a column of a type the CSV export does not know");
    }
    return out;
}

}  // namespace

void export_csv(const std::filesystem::path& results, const std::filesystem::path& csv, Table table) {
    h5::File file = open_results(results);
    const std::string group = table == Table::points ? "points" : "jobs";
    if (!file.is_group(group))
        throw std::runtime_error(results.string() + ": no group /" + group +
                                 (table == Table::points ? " (written by a vibroshear older than replicas)" : ""));
    h5::Group jobs = file.open_group(group);

    std::vector<std::string> names = leading_columns;
    for (const auto& name : jobs.members()) {
        if (std::find(names.begin(), names.end(), name) != names.end() || !jobs.is_dataset(name)) continue;
        const h5::Dataset ds = jobs.open_dataset(name);
        // scalar per row; not the histogram, nor the dimension scales (row and bin indices)
        if (ds.dims().size() == 1 && !ds.is_scale()) names.push_back(name);
    }

    std::vector<std::vector<std::string>> columns;
    std::size_t rows = 0;
    for (std::size_t c = 0; c < names.size(); ++c) {
        h5::Dataset ds = jobs.open_dataset(names[c]);
        if (ds.dims().size() != 1) throw std::runtime_error(ds.where() + " is not one-dimensional");
        columns.push_back(cells(ds));
        if (c == 0) rows = columns.back().size();
        if (columns.back().size() != rows)
            throw std::runtime_error(ds.where() + " has " + std::to_string(columns.back().size()) + " rows, " +
                                     names[0] + " has " + std::to_string(rows));
    }

    const auto write = [&](std::ostream& out) {
        for (std::size_t c = 0; c < names.size(); ++c) out << (c ? "," : "") << quote_if_needed(names[c]);
        out << '\n';
        for (std::size_t r = 0; r < rows; ++r) {
            for (std::size_t c = 0; c < columns.size(); ++c) out << (c ? "," : "") << columns[c][r];
            out << '\n';
        }
    };
    if (csv == "-") {  // standard output, for pipes
        write(std::cout);
        std::cout.flush();
        if (!std::cout) throw std::runtime_error("cannot write the table to standard output");
        return;
    }
    std::ofstream out(csv, std::ios::binary | std::ios::trunc);
    if (!out) throw std::runtime_error("cannot write " + csv.string());
    write(out);
    out.close();
    if (!out) throw std::runtime_error("cannot write " + csv.string());
}

}  // namespace vibroshear
