// The CSV export (sweep/io/export.hpp) of the hand-built sweep of sample_results.hpp: the
// header and a row read from the file, fields quoted as a CSV reader needs, the sidecar
// of units, errors naming the file.
#include <doctest/doctest.h>

#include <algorithm>
#include <charconv>
#include <cstdlib>
#include <filesystem>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "sample_results.hpp"
#include "sweep/io/export.hpp"
#include "sweep/plan/grid.hpp"
#include "sweep/io/job_record.hpp"
#include "sweep/io/results_file.hpp"

#include "results_helpers.hpp"

using namespace vibroshear;
namespace fs = std::filesystem;
using namespace vibroshear::testing::results_tests;

using vibroshear::testing::make_sample_sweep;

TEST_CASE("export_csv: the header and a row, read from the file") {
    const auto sample = make_sample_sweep(false);
    const fs::path path = scratch("export.h5");
    const fs::path csv = scratch("export.csv");
    write_results(path, sample.config, sample.summary, sample.outcomes);
    export_csv(path, csv);
    std::istringstream text(slurp(csv));
    std::string header, line;
    std::getline(text, header);
    // id_hex is left out: id holds the same digits, as 0x + 16 hex digits
    CHECK(header.rfind("p,f,A,u,Gamma,mu,mu_err,mu0,phase,id,reference,replica,point,seed,particles,wall_nx,", 0) == 0);
    CHECK(header.find("id_hex") == std::string::npos);
    CHECK(header.find("status,status_reason,steady,") != std::string::npos);
    CHECK(header.find("H_histogram") == std::string::npos);
    CHECK(header.find("series") == std::string::npos);
    std::vector<std::string> rows;
    while (std::getline(text, line)) rows.push_back(line);
    REQUIRE(rows.size() == 7);
    // row 6: p=10 f=2 A=1; every number the shortest text that reads back to the same double
    const JobSummary& j = sample.summary.jobs[6];
    const auto exact = [](double x) {
        char b[40];
        std::string t(b, std::to_chars(b, b + sizeof b, x).ptr);
        return t.find_first_of(".e") == std::string::npos ? t + ".0" : t;
    };
    const std::string expected = "10.0,2.0,1.0," + exact(j.u) + "," + exact(j.Gamma) + "," + exact(j.mu.value) + "," +
                                 exact(j.mu.std_error) + "," + exact(j.mu0) + ",no_weakening,0x" + id_hex(j.spec.id) +
                                 ",0,0,6,0x000000000000006a,";
    CHECK(rows[6].rfind(expected, 0) == 0);
    for (const double x : {j.u, j.Gamma, j.mu.value, j.mu0}) CHECK(std::strtod(exact(x).c_str(), nullptr) == x);
    // the failed job: NaN statistics, its reason quoted (quotes doubled), status by name
    CHECK(rows[5].rfind("10.0,0.5,0.1,", 0) == 0);
    CHECK(rows[5].find(",nan,nan,") != std::string::npos);
    CHECK(rows[5].find(",failed,\"sphere through a plane, \"\"bottom\"\"\",0,") != std::string::npos);
    CHECK(rows[2].find(",superlubric,") != std::string::npos);
    // the sidecar: every column in the table's order, with its units
    const auto side = nlohmann::json::parse(slurp(csv_sidecar(csv)));
    CHECK(side["table"] == "jobs");
    REQUIRE(side["columns"].size() == static_cast<std::size_t>(std::count(header.begin(), header.end(), ',') + 1));
    CHECK(side["columns"][0]["name"] == "p");
    CHECK(side["columns"][0]["units"] == "rho_p V^2");
    CHECK(side["columns"][1]["units"] == "V/d");
    for (const auto& c : side["columns"]) {
        CAPTURE(c.dump());
        CHECK(c["units"].get<std::string>() != "");
        CHECK(c["description"].get<std::string>() != "");
    }
}

TEST_CASE("csv_field quotes what a CSV reader would split or trim") {
    CHECK(csv_field("ok") == "ok");
    CHECK(csv_field("") == "");
    CHECK(csv_field("non-finite positions, velocities or forces") == "\"non-finite positions, velocities or forces\"");
    CHECK(csv_field("a \"b\"") == "\"a \"\"b\"\"\"");
    CHECK(csv_field("two\nlines") == "\"two\nlines\"");
    CHECK(csv_field(" padded") == "\" padded\"");
}

TEST_CASE("export_csv: errors name the file") {
    CHECK_THROWS_WITH(export_csv(scratch("missing_results.h5"), scratch("x.csv")),
                      doctest::Contains("missing_results.h5"));
    const fs::path record = scratch("export_record.h5");
    write_job_record(record, JobOutcome{});
    CHECK_THROWS_WITH(export_csv(record, scratch("y.csv")),
                      doctest::Contains("export_record.h5 is not a vibroshear results file"));
    const auto sample = make_sample_sweep(false);
    const fs::path path = scratch("export_unwritable.h5");
    write_results(path, sample.config, sample.summary, sample.outcomes);
    CHECK_THROWS_WITH(export_csv(path, fs::path("/nonexistent-dir/t.csv")), doctest::Contains("/nonexistent-dir/t.csv"));
}
