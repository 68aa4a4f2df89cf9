// The results file (sweep/io/results_file.hpp) on the hand-built sweep of sample_results.hpp:
// every /jobs dataset, the root attributes and stored config, time series only when
// asked, the phase diagram, /points.
#include <doctest/doctest.h>

#include <cmath>
#include <cstdint>
#include <filesystem>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "sample_results.hpp"
#include "sweep/io/export.hpp"
#include "sweep/plan/grid.hpp"
#include "sweep/io/h5.hpp"
#include "sweep/io/job_record.hpp"
#include "sweep/io/results_file.hpp"

#include "results_helpers.hpp"

using namespace vibroshear;
namespace fs = std::filesystem;
using namespace vibroshear::testing::results_tests;

namespace {

using testing::make_sample_sweep;

// The expected content of each double column of /jobs, from the structs.
const std::vector<std::pair<std::string, double (*)(const JobSummary&)>> double_columns = {
    {"p", [](const JobSummary& j) { return j.spec.scene.pressure; }},
    {"f", [](const JobSummary& j) { return j.spec.scene.frequency; }},
    {"A", [](const JobSummary& j) { return j.spec.scene.amplitude; }},
    {"u", [](const JobSummary& j) { return j.u; }},
    {"Gamma", [](const JobSummary& j) { return j.Gamma; }},
    {"mu", [](const JobSummary& j) { return j.mu.value; }},
    {"mu_err", [](const JobSummary& j) { return j.mu.std_error; }},
    {"mu_ci_low", [](const JobSummary& j) { return j.mu.ci_low; }},
    {"mu_ci_high", [](const JobSummary& j) { return j.mu.ci_high; }},
    {"mu_block_length", [](const JobSummary& j) { return j.mu.block_length; }},
    {"mu_naive_err", [](const JobSummary& j) { return j.mu.naive_error; }},
    {"mu0", [](const JobSummary& j) { return j.mu0; }},
    {"mu0_err", [](const JobSummary& j) { return j.mu0_err; }},
    {"mu_over_mu0", [](const JobSummary& j) { return j.mu_ratio.value; }},
    {"mu_over_mu0_err", [](const JobSummary& j) { return j.mu_ratio.error; }},
    {"H_mean", [](const JobSummary& j) { return j.H.value; }},
    {"H_err", [](const JobSummary& j) { return j.H.std_error; }},
    {"sigma_H_over_H", [](const JobSummary& j) { return j.sigma_H_over_H.value; }},
    {"sigma_H_over_H_err", [](const JobSummary& j) { return j.sigma_H_over_H.std_error; }},
    {"energy_penalty", [](const JobSummary& j) { return j.energy_penalty; }},
    {"vibration_power", [](const JobSummary& j) { return j.vibration_power; }},
    {"vibration_power_estimate", [](const JobSummary& j) { return j.vibration_power_estimate; }},
    {"shear_power", [](const JobSummary& j) { return j.shear_power; }},
    {"Fz_top", [](const JobSummary& j) { return j.Fz_top; }},
    {"Fz_bottom", [](const JobSummary& j) { return j.Fz_bottom; }},
    {"max_overlap", [](const JobSummary& j) { return j.max_overlap; }},
    {"drift_mu_sigmas", [](const JobSummary& j) { return j.drift_mu.sigmas; }},
    {"drift_H_sigmas", [](const JobSummary& j) { return j.drift_H.sigmas; }},
    {"mu_drift", [](const JobSummary& j) { return j.drift_mu.change; }},
    {"H_drift", [](const JobSummary& j) { return j.drift_H.change; }},
    {"transient", [](const JobSummary& j) { return j.transient; }},
    {"mser_transient", [](const JobSummary& j) { return j.mser_transient; }},
    {"window", [](const JobSummary& j) { return j.window; }},
    {"dt", [](const JobSummary& j) { return j.dt; }},
    {"wall_time", [](const JobSummary& j) { return j.wall_time; }},
    {"H_hist_lo", [](const JobSummary& j) { return j.hist_lo; }},
    {"H_hist_hi", [](const JobSummary& j) { return j.hist_hi; }},
};

}  // namespace

TEST_CASE("results: every /jobs dataset holds its field, one element per job") {
    const auto sample = make_sample_sweep(true);
    const auto& jobs = sample.summary.jobs;
    const fs::path path = scratch("results_jobs.h5");
    write_results(path, sample.config, sample.summary, sample.outcomes);
    h5::File f = open_results(path);
    h5::Group g = f.open_group("jobs");
    for (const auto& [name, get] : double_columns) {
        INFO("dataset /jobs/" << name);
        h5::Dataset ds = g.open_dataset(name);
        CHECK(ds.type_class() == H5T_FLOAT);
        CHECK(!ds.string_attribute("units").empty());
        CHECK(!ds.string_attribute("description").empty());
        const auto v = ds.read<double>();
        REQUIRE(v.size() == jobs.size());
        for (std::size_t i = 0; i < jobs.size(); ++i) CHECK(same_bits(v[i], get(jobs[i])));
    }
    std::vector<std::uint64_t> ids;
    std::vector<std::string> hex, reasons, stops;
    std::vector<std::int64_t> steps, phase, predicted, status, samples;
    std::vector<std::int8_t> reference, steady;
    for (const auto& j : jobs) {
        ids.push_back(j.spec.id);
        hex.push_back(id_hex(j.spec.id));
        reasons.push_back(j.status_reason);
        stops.push_back(j.production_stop);
        steps.push_back(j.steps);
        samples.push_back(static_cast<std::int64_t>(j.mu.samples));
        phase.push_back(static_cast<int>(j.phase));
        predicted.push_back(static_cast<int>(j.predicted));
        status.push_back(static_cast<int>(j.status));
        reference.push_back(j.spec.reference ? 1 : 0);
    }
    CHECK(g.open_dataset("id").read<std::uint64_t>() == ids);
    CHECK(g.open_dataset("id_hex").read_strings() == hex);
    CHECK(g.open_dataset("status_reason").read_strings() == reasons);
    CHECK(g.open_dataset("production_stop").read_strings() == stops);
    CHECK(g.open_dataset("steps").read<std::int64_t>() == steps);
    CHECK(g.open_dataset("samples").read<std::int64_t>() == samples);
    CHECK(g.open_dataset("reference").read<std::int8_t>() == reference);
    CHECK(g.open_dataset("steady").read<std::int8_t>() == std::vector<std::int8_t>{1, 1, 0, 1, 1, 0, 1});
    CHECK(g.open_dataset("phase").read_enum() == phase);
    CHECK(g.open_dataset("phase_predicted").read_enum() == predicted);
    CHECK(g.open_dataset("status").read_enum() == status);
    CHECK(g.open_dataset("phase").enum_type().name_of(2) == "superlubric");
    CHECK(g.open_dataset("status").enum_type().name_of(1) == "drifting");

    h5::Dataset hist = g.open_dataset("H_histogram");
    CHECK(hist.dims() == std::vector<hsize_t>{jobs.size(), testing::sample_bins});
    const auto counts = hist.read<std::int64_t>();
    CHECK(counts[1 * testing::sample_bins + 2] == 12);  // row 1, bin 2
    CHECK(counts[5 * testing::sample_bins + 0] == 0);   // the failed job has none
    CHECK(counts[6 * testing::sample_bins + 3] == 63);
}

TEST_CASE("results: root attributes, summary and the stored config") {
    const auto sample = make_sample_sweep(false);
    const fs::path path = scratch("results_root.h5");
    write_results(path, sample.config, sample.summary, sample.outcomes);
    {
        h5::File f = open_results(path);
        CHECK(f.string_attribute("program") == "vibroshear");
        const std::string version = f.string_attribute("version");
        CHECK((!version.empty() && version.find_first_not_of("0123456789.") == std::string::npos));
        CHECK(!f.string_attribute("git_commit").empty());
        CHECK(f.string_attribute("units") == "d = rho_p = V = 1; time d/V; pressure rho_p V^2; force rho_p V^2 d^2");
        CHECK(f.attribute<std::int64_t>("layout_version") == 1);
        CHECK(f.string_attribute("config") == sample.config.resolved.dump(2));
        h5::Group s = f.open_group("summary");
        CHECK(s.attribute<double>("fit_c") == 0.125);
        CHECK(s.attribute<double>("fit_c_err") == 0.0078125);
        CHECK(s.attribute<double>("fit_chi2_per_dof") == 0.5);
        CHECK(s.attribute<std::int64_t>("fit_points") == 3);
        CHECK(s.attribute<std::int64_t>("jobs") == 7);
        CHECK(s.attribute<std::int64_t>("finished") == 6);
        CHECK(s.attribute<std::int64_t>("drifting") == 1);
        CHECK(s.attribute<std::int64_t>("failed") == 1);
        CHECK(s.attribute<std::int64_t>("phase_compared") == 4);
        CHECK(s.attribute<std::int64_t>("phase_agree") == 2);
    }
    CHECK(read_results_config(path) == sample.config.resolved);
    {
        // provenance: when, where, what command, which build
        Provenance provenance;
        provenance.command_line = "vibroshear sweep c.json --out x.h5";
        provenance.threads = 2;
        write_results(path, sample.config, sample.summary, sample.outcomes, provenance);
        h5::File f = open_results(path);
        const std::string created = f.string_attribute("created");
        CHECK(created.size() == 20);
        CHECK(created[4] == '-');
        CHECK(created[10] == 'T');
        CHECK(created.back() == 'Z');
        CHECK_FALSE(f.string_attribute("host").empty());
        CHECK(f.string_attribute("command_line") == "vibroshear sweep c.json --out x.h5");
        CHECK(f.attribute<std::int64_t>("threads") == 2);
        CHECK(f.string_attribute("build").find(", MPI ") != std::string::npos);
    }
    const fs::path record = scratch("results_root_record.h5");
    write_job_record(record, sample.outcomes[0]);
    CHECK_THROWS_WITH(read_results_config(record), doctest::Contains("is not a vibroshear results file"));
    CHECK_THROWS_WITH(read_results_config(scratch("absent.h5")), doctest::Contains("absent.h5"));
}

TEST_CASE("results: time series are written only when asked") {
    for (bool asked : {true, false}) {
        const auto sample = make_sample_sweep(asked);
        const fs::path path = scratch(asked ? "results_series_on.h5" : "results_series_off.h5");
        write_results(path, sample.config, sample.summary, sample.outcomes);
        h5::File f = open_results(path);
        h5::Group jobs = f.open_group("jobs");
        CHECK(jobs.exists("series") == asked);
        if (!asked) continue;
        h5::Group series = jobs.open_group("series");
        CHECK(series.members().size() == sample.outcomes.size());
        for (std::size_t i = 0; i < sample.outcomes.size(); ++i) {
            const TimeSeries& s = sample.outcomes[i].series;
            h5::Group g = series.open_group(id_hex(sample.outcomes[i].spec.id));
            CHECK(g.attribute<std::int64_t>("job_index") == static_cast<std::int64_t>(i));
            CHECK(g.open_dataset("t").read<double>() == s.t);
            CHECK(g.open_dataset("H").read<double>() == s.H);
            CHECK(g.open_dataset("mu").read<double>() == s.mu);
            CHECK(g.open_dataset("Fz_top").read<double>() == s.Fz_top);
            CHECK(g.open_dataset("Fz_bottom").read<double>() == s.Fz_bottom);
            CHECK(g.open_dataset("power").read<double>() == s.power);
            CHECK(g.open_dataset("max_overlap").read<double>() == s.max_overlap);
            CHECK(g.open_dataset("mu").string_attribute("units") == "1");
        }
    }
}

TEST_CASE("results: the phase diagram puts each finished point in its cell, NaN elsewhere") {
    const auto sample = make_sample_sweep(false);
    const auto& points = sample.summary.points;
    const fs::path path = scratch("results_diagram.h5");
    write_results(path, sample.config, sample.summary, sample.outcomes);
    h5::File f = open_results(path);
    h5::Group g = f.open_group("phase_diagram");
    CHECK(g.open_dataset("p").read<double>() == std::vector<double>{1, 10});
    CHECK(g.open_dataset("f").read<double>() == std::vector<double>{0.5, 2});
    CHECK(g.open_dataset("A").read<double>() == std::vector<double>{0.1, 1});
    h5::Dataset mu_ds = g.open_dataset("mu");
    CHECK(mu_ds.dims() == std::vector<hsize_t>{2, 2, 2});
    for (const char* scale : {"p", "f", "A"}) CHECK(g.open_dataset(scale).is_scale());
    CHECK(mu_ds.is_attached(g.open_dataset("p"), 0));
    CHECK(mu_ds.is_attached(g.open_dataset("f"), 1));
    CHECK(mu_ds.is_attached(g.open_dataset("A"), 2));
    CHECK(g.open_dataset("mu0").is_attached(g.open_dataset("p"), 0));

    const auto mu = mu_ds.read<double>();
    const auto ratio = g.open_dataset("mu_over_mu0").read<double>();
    const auto gamma = g.open_dataset("Gamma").read<double>();
    const auto phase = g.open_dataset("phase").read<std::int8_t>();
    const auto row = g.open_dataset("job_index").read<std::int64_t>();
    const auto point_row = g.open_dataset("point_index").read<std::int64_t>();
    const auto h_mean = g.open_dataset("H_mean").read<double>();
    const auto sigma_h = g.open_dataset("sigma_H_over_H").read<double>();
    const auto spread = g.open_dataset("mu_spread").read<double>();
    const auto steady = g.open_dataset("steady").read<std::int8_t>();
    const auto predicted = g.open_dataset("phase_predicted").read<std::int8_t>();
    for (const char* name : {"H_mean", "sigma_H_over_H", "phase_predicted", "steady", "n_replicas", "point_index"})
        CHECK(g.open_dataset(name).is_attached(g.open_dataset("A"), 2));
    auto cell = [](int ip, int jf, int ka) { return static_cast<std::size_t>((ip * 2 + jf) * 2 + ka); };
    // finished points: rows 1, 2 (drifting still finished), 3, 6
    const std::pair<std::size_t, std::size_t> filled[] = {{cell(0, 0, 0), 1}, {cell(0, 0, 1), 2}, {cell(0, 1, 0), 3},
                                                          {cell(1, 1, 1), 6}};
    for (auto [c, i] : filled) {
        CHECK(same_bits(mu[c], points[i].mu.value));
        CHECK(same_bits(ratio[c], points[i].mu_ratio.value));
        CHECK(same_bits(gamma[c], points[i].Gamma));
        CHECK(same_bits(h_mean[c], points[i].H.value));
        CHECK(same_bits(sigma_h[c], points[i].sigma_H_over_H.value));
        CHECK(same_bits(spread[c], points[i].mu.spread));
        CHECK(phase[c] == static_cast<int>(points[i].phase));
        CHECK(predicted[c] == static_cast<int>(points[i].predicted));
        CHECK(steady[c] == (points[i].steady ? 1 : 0));
        CHECK(row[c] == static_cast<std::int64_t>(points[i].jobs.front()));
        CHECK(point_row[c] == static_cast<std::int64_t>(i));
    }
    // no job at all
    for (std::size_t c : {cell(0, 1, 1), cell(1, 0, 1), cell(1, 1, 0)}) {
        CHECK(std::isnan(mu[c]));
        CHECK(std::isnan(gamma[c]));
        CHECK(phase[c] == -1);
        CHECK(row[c] == -1);
    }
    // the failed job: parameters known, nothing measured
    CHECK(std::isnan(mu[cell(1, 0, 0)]));
    CHECK(std::isnan(ratio[cell(1, 0, 0)]));
    CHECK(phase[cell(1, 0, 0)] == -1);
    CHECK(same_bits(gamma[cell(1, 0, 0)], points[5].Gamma));
    CHECK(g.open_dataset("status").read<std::int8_t>()[cell(1, 0, 0)] == 2);
    CHECK(row[cell(1, 0, 0)] == 5);
    // mu0 over p from the reference points, rows 0 and 4
    const auto mu0 = g.open_dataset("mu0").read<double>();
    const auto mu0_err = g.open_dataset("mu0_err").read<double>();
    CHECK(same_bits(mu0[0], points[0].mu.value));
    CHECK(same_bits(mu0[1], points[4].mu.value));
    CHECK(same_bits(mu0_err[1], points[4].mu.std_error));
    CHECK(g.open_dataset("reference_point").read<std::int64_t>() == std::vector<std::int64_t>{0, 4});
}

TEST_CASE("results: /points has a row per state point, /jobs its replica and point") {
    const auto sample = make_sample_sweep(false);
    const fs::path path = scratch("results_points.h5");
    write_results(path, sample.config, sample.summary, sample.outcomes);
    h5::File f = open_results(path);
    h5::Group g = f.open_group("points");
    const auto& points = sample.summary.points;
    const auto mu = g.open_dataset("mu").read<double>();
    const auto err = g.open_dataset("mu_err").read<double>();
    const auto spread = g.open_dataset("mu_spread").read<double>();
    const auto hi = g.open_dataset("mu_ci_high").read<double>();
    const auto n = g.open_dataset("n_replicas").read<std::int64_t>();
    const auto finished = g.open_dataset("n_finished").read<std::int64_t>();
    const auto first = g.open_dataset("first_job").read<std::int64_t>();
    const auto phase = g.open_dataset("phase").read_enum();
    REQUIRE(mu.size() == points.size());
    for (std::size_t i = 0; i < points.size(); ++i) {
        CHECK(same_bits(mu[i], points[i].mu.value));
        CHECK(same_bits(err[i], points[i].mu.std_error));
        CHECK(same_bits(spread[i], points[i].mu.spread));
        CHECK(same_bits(hi[i], points[i].mu.ci_high));
        CHECK(n[i] == 1);
        CHECK(finished[i] == points[i].n_finished);
        CHECK(first[i] == static_cast<std::int64_t>(i));
        CHECK(phase[i] == static_cast<int>(points[i].phase));
    }
    CHECK(phase[5] == -1);  // the failed point: none
    CHECK(g.open_dataset("phase").enum_type().name_of(3) == "undetermined");
    CHECK(g.open_dataset("phase").enum_type().name_of(-1) == "none");
    for (const char* name : {"p", "f", "A", "u", "Gamma", "mu", "mu_err", "mu_spread", "n_replicas", "mu0",
                             "mu_over_mu0", "H_mean", "sigma_H_over_H", "phase", "steady"})
        CHECK(g.open_dataset(name).has_attribute("units"));
    h5::Group jobs = f.open_group("jobs");
    CHECK(jobs.open_dataset("replica").read<std::int64_t>() == std::vector<std::int64_t>(7, 0));
    CHECK(jobs.open_dataset("point").read<std::int64_t>() == std::vector<std::int64_t>{0, 1, 2, 3, 4, 5, 6});
    CHECK(jobs.open_dataset("seed").read<std::uint64_t>()[3] == 103);
    CHECK(jobs.open_dataset("phase").read_enum()[5] == -1);
    CHECK(f.open_group("summary").attribute<std::int64_t>("points") == 7);
    CHECK(f.open_group("summary").attribute<std::int64_t>("phase_undetermined") == 1);

    const fs::path csv = scratch("export_points.csv");
    export_csv(path, csv, Table::points);
    std::istringstream text(slurp(csv));
    std::string header, line;
    std::getline(text, header);
    CHECK(header.rfind("p,f,A,u,Gamma,mu,mu_err,mu0,phase,reference,particles,wall_nx,wall_ny,stiffness,auto_stiffness,dt_fraction,production,n_replicas,", 0) == 0);
    CHECK(header.find(",mu_spread,") != std::string::npos);
    int rows = 0;
    while (std::getline(text, line)) ++rows;
    CHECK(rows == 7);
}
