// CSV export, read from the results file's /jobs (not from the program's structs),
// so any results file can be exported, whichever run wrote it.
#include "sweep/io/export.hpp"

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <functional>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <stdexcept>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "sweep/io/h5.hpp"
#include "sweep/io/io_error.hpp"
#include "sweep/io/results_file.hpp"

namespace vibroshear {

namespace {

// The table's first columns, in this order; the other scalar /jobs datasets follow.
const std::vector<std::string> leading_columns = {"p", "f", "A", "u", "Gamma", "mu", "mu_err", "mu0", "phase"};

// The shortest text that reads back to the same binary64 (std::to_chars), so a table
// holds the file's values exactly; nan, inf and -inf as such (numpy and pandas read them).
// "numbers as the shortest text": the sidecar's format says so.
std::string format_double(double x) {
    if (std::isnan(x)) return "nan";
    if (std::isinf(x)) return x > 0 ? "inf" : "-inf";
    char buffer[40];
    const auto r = std::to_chars(buffer, buffer + sizeof buffer, x);
    std::string text(buffer, r.ptr);
    // A whole number keeps a decimal point ("4.0", not "4"), so that readers that guess
    // types (numpy.genfromtxt, pandas) read every float column as floats.
    if (text.find_first_of(".e") == std::string::npos) text += ".0";
    return text;
}

// A uint64 (id, seed) as a C/Python hexadecimal literal, 0x and 16 digits: no reader
// turns it into a binary64 and loses digits (pandas keeps it as text, int(v, 16);
// numpy.genfromtxt reads it as a long double, exact where that has 64 significant bits).
std::string format_uint64(std::uint64_t x) {
    char buffer[24];
    std::snprintf(buffer, sizeof buffer, "0x%016llx", static_cast<unsigned long long>(x));
    return buffer;
}

}  // namespace

// RFC 4180: a field with a comma, a double quote, a line break or space at either end
// goes in double quotes, its quotes doubled; any other field as it is.
std::string csv_field(const std::string& s) {
    const bool padded = !s.empty() && (s.front() == ' ' || s.back() == ' ');
    if (!padded && s.find_first_of(",\"\r\n") == std::string::npos) return s;
    std::string out = "\"";
    for (char c : s) {
        if (c == '"') out += '"';
        out += c;
    }
    return out + "\"";
}

namespace {

struct Column {
    std::string name, dtype, units, description;
    std::vector<std::string> cells;
};

std::string attribute_or_empty(const h5::Dataset& ds, const char* name) {
    return ds.has_attribute(name) ? ds.string_attribute(name) : std::string();
}

// One column: its cells as text, and what the sidecar says of it.
Column column(const h5::Dataset& ds, const std::string& name) {
    Column c{name, "", attribute_or_empty(ds, "units"), attribute_or_empty(ds, "description"), {}};
    switch (ds.type_class()) {
    case H5T_FLOAT:
        c.dtype = "float64";
        for (double x : ds.read<double>()) c.cells.push_back(format_double(x));
        break;
    case H5T_INTEGER:
        if (ds.is_unsigned()) {
            c.dtype = "uint64 as 0x + 16 hexadecimal digits";
            for (std::uint64_t x : ds.read<std::uint64_t>()) c.cells.push_back(format_uint64(x));
        } else {
            c.dtype = "int64";
            for (std::int64_t x : ds.read<std::int64_t>()) c.cells.push_back(std::to_string(x));
        }
        break;
    case H5T_ENUM: {
        const h5::EnumType type = ds.enum_type();
        c.dtype = "string (enumeration member name)";
        for (std::int64_t x : ds.read_enum()) {
            const std::string_view member = type.name_of(x);
            c.cells.push_back(member.empty() ? std::to_string(x) : std::string(member));
        }
        break;
    }
    case H5T_STRING:
        c.dtype = "string";
        for (const auto& s : ds.read_strings()) c.cells.push_back(csv_field(s));
        break;
    default:
        throw std::runtime_error(ds.where() + ": a column of a type the CSV export does not know");
    }
    return c;
}

}  // namespace

std::filesystem::path csv_sidecar(const std::filesystem::path& csv) { return csv.string() + ".json"; }

void export_csv(const std::filesystem::path& results, const std::filesystem::path& csv, Table table) {
    h5::File file = open_results(results);
    const std::string group = table == Table::points ? "points" : table == Table::boundaries ? "boundaries" : "jobs";
    if (!file.is_group(group))
        throw std::runtime_error(results.string() + ": no group /" + group +
                                 (table == Table::points       ? " (written by a vibroshear older than replicas)"
                                  : table == Table::boundaries ? " (written by a vibroshear older than boundaries)"
                                                               : ""));
    h5::Group jobs = file.open_group(group);

    std::vector<std::string> names =
        table == Table::boundaries ? std::vector<std::string>{"p", "A", "boundary", "u_low", "u_high", "status"}
                                   : leading_columns;
    for (const auto& name : jobs.members()) {
        if (std::find(names.begin(), names.end(), name) != names.end() || !jobs.is_dataset(name)) continue;
        if (name == "id_hex") continue;  // the column id holds the same digits (0x + id_hex)
        const h5::Dataset ds = jobs.open_dataset(name);
        // scalar per row; not the histogram, nor the dimension scales (row and bin indices)
        if (ds.dims().size() == 1 && !ds.is_scale()) names.push_back(name);
    }

    std::vector<Column> columns;
    std::size_t rows = 0;
    for (std::size_t c = 0; c < names.size(); ++c) {
        h5::Dataset ds = jobs.open_dataset(names[c]);
        if (ds.dims().size() != 1) throw std::runtime_error(ds.where() + " is not one-dimensional");
        columns.push_back(column(ds, names[c]));
        if (c == 0) rows = columns.back().cells.size();
        if (columns.back().cells.size() != rows)
            throw std::runtime_error(ds.where() + " has " + std::to_string(columns.back().cells.size()) + " rows, " +
                                     names[0] + " has " + std::to_string(rows));
    }

    const auto write = [&](std::ostream& out) {
        for (std::size_t c = 0; c < columns.size(); ++c) out << (c ? "," : "") << csv_field(columns[c].name);
        out << '\n';
        for (std::size_t r = 0; r < rows; ++r) {
            for (std::size_t c = 0; c < columns.size(); ++c) out << (c ? "," : "") << columns[c].cells[r];
            out << '\n';
        }
    };
    if (csv == "-") {  // standard output, for pipes (no sidecar)
        write(std::cout);
        std::cout.flush();
        if (!std::cout) throw std::runtime_error("cannot write the table to standard output");
        return;
    }
    const auto to_file = [](const std::filesystem::path& path, const std::function<void(std::ostream&)>& put) {
        write_atomically(path, [&](const std::filesystem::path& tmp) {
            errno = 0;
            std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
            if (!out) throw_io_error("cannot create", tmp, errno != 0 ? errno : EIO);
            put(out);
            out.close();
            if (!out) throw_io_error("cannot write", tmp, errno != 0 ? errno : EIO);
        });
    };
    to_file(csv, write);
    // The sidecar: units, dtype and meaning of every column, in the table's order.
    nlohmann::ordered_json side;
    side["table"] = group;
    side["source"] = results.string();
    side["rows"] = rows;
    side["format"] =
        "RFC 4180: comma-separated, one header line of column names, then one line per row; a text field in "
        "double quotes when it holds a comma, a double quote (doubled) or a line break; numbers as the shortest "
        "text that reads back to the file's binary64 (a whole number with .0); nan where the file has NaN; uint64 columns (id, seed) as "
        "0x + 16 hexadecimal digits; enumerations (phase, status) as member names";
    side["units_system"] = file.has_attribute("units") ? file.string_attribute("units") : std::string();
    nlohmann::ordered_json list = nlohmann::ordered_json::array();
    for (const Column& c : columns)
        list.push_back({{"name", c.name}, {"units", c.units}, {"dtype", c.dtype}, {"description", c.description}});
    side["columns"] = list;
    to_file(csv_sidecar(csv), [&side](std::ostream& out) { out << side.dump(2) << '\n'; });
}

}  // namespace vibroshear
