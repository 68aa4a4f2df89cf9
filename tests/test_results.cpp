// The HDF5 layer: RAII wrappers, job records, the results file and its CSV export.
#include <doctest/doctest.h>

#include <algorithm>
#include <bit>
#include <charconv>
#include <cstdlib>
#include <cmath>
#include <cstring>
#include <fstream>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "sample_results.hpp"
#include "sweep/io/export.hpp"
#include "sweep/plan/grid.hpp"
#include "sweep/io/h5.hpp"
#include "sweep/io/job_record.hpp"
#include "sweep/io/results_file.hpp"

using namespace vibroshear;
namespace fs = std::filesystem;

namespace {

// A fresh path per test case (ctest may run cases in parallel).
fs::path scratch(const std::string& name) {
    const fs::path dir = fs::path(VIBROSHEAR_BINARY_DIR) / "tests" / "results_scratch";
    fs::create_directories(dir);
    fs::remove(dir / name);
    return dir / name;
}

std::string error_of(auto&& f) {
    try {
        f();
    } catch (const std::exception& e) {
        return e.what();
    }
    return "(no exception)";
}

bool same_bits(double a, double b) { return std::bit_cast<std::uint64_t>(a) == std::bit_cast<std::uint64_t>(b); }

std::string slurp(const fs::path& p) {
    std::ifstream in(p);
    std::stringstream s;
    s << in.rdbuf();
    return s.str();
}

}  // namespace

TEST_CASE("h5: datasets of every element type round trip") {
    const fs::path path = scratch("dtypes.h5");
    const std::vector<double> d = {1.5, -0.0, std::numeric_limits<double>::quiet_NaN(), 1e-300};
    const std::vector<double> m = {1, 2, 3, 4, 5, 6};
    const std::vector<std::int64_t> i64 = {std::numeric_limits<std::int64_t>::min(), -1, 0, 42};
    const std::vector<std::uint64_t> u64 = {std::numeric_limits<std::uint64_t>::max(), 0, 7};
    const std::vector<std::int8_t> i8 = {-128, -1, 0, 127};
    const std::vector<std::uint8_t> u8 = {0, 200, 255};
    const std::vector<std::string> text = {"ok", "", "µ, \"quoted\"", "a longer string"};
    const h5::EnumType colours{{{"red", 0}, {"green", 1}, {"blue", 2}}};
    const std::vector<std::int8_t> e = {2, 0, 1, 2};
    {
        h5::File f = h5::File::create(path);
        h5::Group g = f.create_group("g");
        g.write<double>("d", d);
        g.write<double>("m", m, {2, 3});
        g.write<std::int64_t>("i64", i64, {2, 2});
        g.write<std::uint64_t>("u64", u64);
        g.write<std::int8_t>("i8", i8);
        g.write<std::uint8_t>("u8", u8);
        g.write<double>("empty", std::vector<double>{});
        g.write_strings("vlen", text, h5::StringLayout::variable);
        g.write_strings("fixed", text, h5::StringLayout::fixed);
        g.write_enum("enum", e, colours);
        CHECK_THROWS_WITH(g.write_enum("bad", std::vector<std::int8_t>{3}, colours),
                          doctest::Contains("is not a value of its enum"));
        CHECK_THROWS_WITH(g.write<double>("shape", m, {4, 2}), doctest::Contains("shape does not match"));
    }
    h5::File f = h5::File::open_read(path);
    h5::Group g = f.open_group("g");
    const auto rd = g.open_dataset("d").read<double>();
    REQUIRE(rd.size() == d.size());
    for (std::size_t k = 0; k < d.size(); ++k) CHECK(same_bits(rd[k], d[k]));
    CHECK(g.open_dataset("m").dims() == std::vector<hsize_t>{2, 3});
    CHECK(g.open_dataset("m").read<double>() == m);
    CHECK(g.open_dataset("i64").read<std::int64_t>() == i64);
    CHECK(g.open_dataset("i64").dims() == std::vector<hsize_t>{2, 2});
    CHECK(g.open_dataset("u64").read<std::uint64_t>() == u64);
    CHECK(g.open_dataset("u64").is_unsigned());
    CHECK(g.open_dataset("i8").read<std::int8_t>() == i8);
    CHECK(g.open_dataset("u8").read<std::uint8_t>() == u8);
    CHECK(g.open_dataset("empty").read<double>().empty());
    CHECK(g.open_dataset("vlen").read_strings() == text);
    CHECK(g.open_dataset("vlen").is_variable_string());
    CHECK(g.open_dataset("fixed").read_strings() == text);
    CHECK_FALSE(g.open_dataset("fixed").is_variable_string());
    h5::Dataset en = g.open_dataset("enum");
    CHECK(en.type_class() == H5T_ENUM);
    CHECK(en.read_enum() == std::vector<std::int64_t>{2, 0, 1, 2});
    CHECK(en.enum_type().members == colours.members);
    CHECK(g.members() == std::vector<std::string>{"d", "m", "i64", "u64", "i8", "u8", "empty", "vlen", "fixed", "enum"});
    CHECK(g.is_dataset("d"));
    CHECK_FALSE(f.is_dataset("g"));
    CHECK(f.is_group("g"));
    CHECK_THROWS_WITH(g.open_dataset("vlen").read<double>(), doctest::Contains("not a numeric dataset"));
}

TEST_CASE("h5: attributes round trip and replace") {
    const fs::path path = scratch("attributes.h5");
    const std::vector<std::int8_t> flags = {0, 1, 2};
    const std::vector<double> values = {0.5, -2.0};
    {
        h5::File f = h5::File::create(path);
        f.write_attribute("x", 0.1);
        f.write_attribute("n", std::int64_t{-5});
        f.write_attribute("id", std::numeric_limits<std::uint64_t>::max());
        f.write_attribute("s", "d = rho_p = V = 1, µ");
        f.write_attribute("empty", "");
        f.write_attribute("flags", std::span<const std::int8_t>(flags));
        f.write_attribute("values", std::span<const double>(values));
        f.write_attribute("n", std::int64_t{9});  // replaces
        h5::Dataset ds = f.write<double>("d", values);
        ds.write_attribute("units", "d/V");
    }
    h5::File f = h5::File::open_read(path);
    CHECK(same_bits(f.attribute<double>("x"), 0.1));
    CHECK(f.attribute<std::int64_t>("n") == 9);
    CHECK(f.attribute<double>("n") == 9.0);
    CHECK(f.attribute<std::uint64_t>("id") == std::numeric_limits<std::uint64_t>::max());
    CHECK(f.string_attribute("s") == "d = rho_p = V = 1, µ");
    CHECK(f.string_attribute("empty").empty());
    CHECK(f.open_attribute("flags").read<std::int8_t>() == flags);
    CHECK(f.open_attribute("values").read<double>() == values);
    CHECK(f.open_dataset("d").string_attribute("units") == "d/V");
    CHECK(f.attribute_names() == std::vector<std::string>{"empty", "flags", "id", "n", "s", "values", "x"});
    CHECK_THROWS_WITH(f.attribute<double>("values"), doctest::Contains("not a single value"));
    CHECK_THROWS_WITH(f.attribute<double>("missing"), doctest::Contains("attributes.h5:/@missing"));
    CHECK_THROWS_WITH(f.open_dataset("d").string_attribute("nope"), doctest::Contains("attributes.h5:/d@nope"));
}

TEST_CASE("h5: errors name the file and the object") {
    const fs::path missing = scratch("does_not_exist.h5");
    CHECK_THROWS_WITH(h5::File::open_read(missing), doctest::Contains(missing.string().c_str()));
    const fs::path text = scratch("not_hdf5.h5");
    std::ofstream(text) << "plain text\n";
    CHECK_THROWS_WITH(h5::File::open_read(text), doctest::Contains("not_hdf5.h5: not an HDF5 file"));
    CHECK_THROWS_WITH(h5::File::create(fs::path("/nonexistent-dir/x.h5")), doctest::Contains("/nonexistent-dir/x.h5"));
    const fs::path path = scratch("errors.h5");
    h5::File f = h5::File::create(path);
    h5::Group g = f.create_group("jobs");
    g.write<double>("mu", std::vector<double>{1.0});
    CHECK_THROWS_WITH(g.open_dataset("nu"), doctest::Contains("errors.h5:/jobs/nu"));
    CHECK_THROWS_WITH(f.open_group("nothing"), doctest::Contains("errors.h5:/nothing"));
    CHECK_THROWS_WITH(g.write<double>("mu", std::vector<double>{2.0}), doctest::Contains("errors.h5:/jobs/mu"));
}

TEST_CASE("h5: no identifier is left open, also after an exception") {
    REQUIRE(h5::open_object_count() == 0);
    const fs::path path = scratch("leak.h5");
    {
        h5::File f = h5::File::create(path);
        h5::Group g = f.create_group("g");
        h5::Dataset d = g.write<double>("x", std::vector<double>{1, 2});
        d.make_scale("x");
        h5::Dataset y = g.write<double>("y", std::vector<double>{3, 4});
        y.attach_scale(d, 0);
        g.write_attribute("a", "text");
        CHECK(h5::open_object_count() > 0);
        CHECK_THROWS(g.open_dataset("z"));
        CHECK_THROWS(g.write<double>("x", std::vector<double>{1}));
    }
    CHECK(h5::open_object_count() == 0);
    {
        h5::File f = h5::File::open_read(path);
        h5::Group g = f.open_group("g");
        (void)g.open_dataset("y").read<double>();
        (void)g.string_attribute("a");
        CHECK(g.open_dataset("y").is_attached(g.open_dataset("x"), 0));
        CHECK(g.open_dataset("x").is_scale());
        CHECK_THROWS(g.attribute<double>("a"));
    }
    CHECK(h5::open_object_count() == 0);
    {
        h5::Handle a(H5Screate(H5S_SCALAR), H5Sclose);
        h5::Handle b = std::move(a);
        CHECK_FALSE(a.valid());
        CHECK(b.valid());
        CHECK(H5Iis_valid(b.get()) > 0);
    }
}

// A field added to these structs must be added to the job record (job_record.cpp).
static_assert(sizeof(SceneParams) == 168, "SceneParams changed: store the new field in the job record");
static_assert(sizeof(RunParams) == 64, "RunParams changed: store the new field in the job record");
static_assert(sizeof(JobSpec) == 248, "JobSpec changed: store the new field in the job record");

TEST_CASE("job record: every field of an outcome reads back bitwise equal") {
    JobOutcome o;
    o.spec.id = 0xfedcba9876543210ULL;
    o.spec.reference = true;
    SceneParams& s = o.spec.scene;
    s.particles = 1234;
    s.restitution = 0.1 + 0.2;
    s.friction = 0.3;
    s.stiffness = 1e4 / 3.0;
    s.dt_fraction = 1.0 / 7.0;
    s.gravity = -0.0;
    s.wall_nx = 17;
    s.wall_ny = 14;
    s.initial_packing = 0.33;
    s.skin = 0.21;
    s.shear_speed = 0.75;
    s.pressure = 31.622776601683793;
    s.frequency = 2.0 / 3.0;
    s.amplitude = std::nextafter(1.0, 2.0);
    s.seed = std::numeric_limits<std::uint64_t>::max() - 5;
    RunParams& r = o.spec.run;
    r.transient = 12.5;
    r.production = 33.3;
    r.sample_interval = 0.07;
    r.checkpoint_interval = 4.4;
    r.histogram_bins = 17;
    r.target_error = 0.0123;
    r.max_production = 99.5;
    r.start = StartKind::dilated;
    o.failed = true;
    o.failure = "non-finite force, \"sphere 12\"";
    o.failure_time = 17.25;
    o.steps = 9876543210LL;
    o.transient_steps = 123456789LL;
    o.dt = 1.0 / 3000.0;
    o.wall_time = 12.345;
    o.window = 30.0;
    o.production_stop = "cap reached: mu drifts (3.4 sigma)";
    o.max_overlap = 0.0123;
    for (int k = 0; k < 5; ++k) {
        const double x = 1.0 / (k + 3);
        o.series.t.push_back(x);
        o.series.H.push_back(x + 20);
        o.series.mu.push_back(-x);
        o.series.Fz_top.push_back(x * 1e3);
        o.series.Fz_bottom.push_back(std::numeric_limits<double>::quiet_NaN());
        o.series.power.push_back(std::numeric_limits<double>::infinity());
        o.series.max_overlap.push_back(x * 1e-3);
    }
    const fs::path path = scratch("record.h5");
    write_job_record(path, o);
    const JobOutcome b = read_job_record(path);
    CHECK(b.spec.id == o.spec.id);
    CHECK(b.spec.reference == o.spec.reference);
    const SceneParams& t = b.spec.scene;
    CHECK(t.particles == s.particles);
    CHECK(t.wall_nx == s.wall_nx);
    CHECK(t.wall_ny == s.wall_ny);
    CHECK(t.seed == s.seed);
    for (auto [x, y] : {std::pair{t.restitution, s.restitution}, {t.friction, s.friction}, {t.stiffness, s.stiffness},
                        {t.dt_fraction, s.dt_fraction}, {t.gravity, s.gravity}, {t.initial_packing, s.initial_packing},
                        {t.skin, s.skin}, {t.shear_speed, s.shear_speed}, {t.pressure, s.pressure},
                        {t.frequency, s.frequency}, {t.amplitude, s.amplitude}, {b.spec.run.transient, r.transient},
                        {b.spec.run.production, r.production}, {b.spec.run.sample_interval, r.sample_interval},
                        {b.spec.run.checkpoint_interval, r.checkpoint_interval}, {b.failure_time, o.failure_time},
                        {b.spec.run.target_error, r.target_error}, {b.spec.run.max_production, r.max_production},
                        {b.dt, o.dt}, {b.wall_time, o.wall_time}, {b.window, o.window},
                        {b.max_overlap, o.max_overlap}})
        CHECK(same_bits(x, y));
    CHECK(b.spec.run.histogram_bins == r.histogram_bins);
    CHECK(b.spec.run.start == StartKind::dilated);
    CHECK(b.failed == o.failed);
    CHECK(b.failure == o.failure);
    CHECK(b.production_stop == o.production_stop);
    CHECK(b.steps == o.steps);
    CHECK(b.transient_steps == o.transient_steps);
    auto same_series = [](const std::vector<double>& x, const std::vector<double>& y) {
        return x.size() == y.size() && (x.empty() || std::memcmp(x.data(), y.data(), x.size() * sizeof(double)) == 0);
    };
    CHECK(same_series(b.series.t, o.series.t));
    CHECK(same_series(b.series.H, o.series.H));
    CHECK(same_series(b.series.mu, o.series.mu));
    CHECK(same_series(b.series.Fz_top, o.series.Fz_top));
    CHECK(same_series(b.series.Fz_bottom, o.series.Fz_bottom));
    CHECK(same_series(b.series.power, o.series.power));
    CHECK(same_series(b.series.max_overlap, o.series.max_overlap));

    JobOutcome empty;  // defaults and no samples survive too
    write_job_record(path, empty);
    const JobOutcome e = read_job_record(path);
    CHECK(e.series.size() == 0);
    CHECK(e.failure.empty());
    CHECK_FALSE(e.failed);
    CHECK(e.spec.scene.particles == 3150);
}

TEST_CASE("job record: one written before adaptive production reads as target off, stopped by its window") {
    JobOutcome o;
    o.spec.run.target_error = 0.5;  // removed below, with the cap and production_stop
    o.spec.run.max_production = 1000;
    o.production_stop = "target met";
    const fs::path path = scratch("record_old.h5");
    write_job_record(path, o);
    {
        h5::Handle file(H5Fopen(path.c_str(), H5F_ACC_RDWR, H5P_DEFAULT), H5Fclose);
        // (records of that age had no checksum either)
        for (const char* name : {"run.target_error", "run.max_production", "production_stop", "checksum"})
            REQUIRE(H5Adelete(file.get(), name) >= 0);
    }
    const JobOutcome b = read_job_record(path);
    CHECK(b.spec.run.target_error == 0);
    CHECK(b.spec.run.max_production == 0);
    CHECK(b.production_stop == "window");
    o.failed = true;  // a failed job's production did not end by a rule
    write_job_record(path, o);
    {
        h5::Handle file(H5Fopen(path.c_str(), H5F_ACC_RDWR, H5P_DEFAULT), H5Fclose);
        REQUIRE(H5Adelete(file.get(), "production_stop") >= 0);
        REQUIRE(H5Adelete(file.get(), "checksum") >= 0);
    }
    CHECK(read_job_record(path).production_stop.empty());
}

TEST_CASE("job record: the contact law and dispersity round trip, and a record from before them (and friction) reads as linear and monodisperse, checksum and all") {
    JobOutcome o;
    o.spec.scene.contact_law = ContactLaw::hertz;
    o.spec.scene.dispersity = 0.35;
    const fs::path path = scratch("record_law.h5");
    write_job_record(path, o);
    CHECK(read_job_record(path).spec.scene.contact_law == ContactLaw::hertz);
    CHECK(read_job_record(path).spec.scene.dispersity == 0.35);
    o.spec.scene.dispersity = 0.0;
    // A linear job's record: its checksum leaves the law out (it is the checksum of a
    // record of before), so without the attribute, as an older vibroshear wrote it, it
    // still reads.
    o.spec.scene.contact_law = ContactLaw::linear;
    write_job_record(path, o);
    {
        h5::Handle file(H5Fopen(path.c_str(), H5F_ACC_RDWR, H5P_DEFAULT), H5Fclose);
        REQUIRE(H5Adelete(file.get(), "scene.contact_law") >= 0);
        REQUIRE(H5Adelete(file.get(), "scene.dispersity") >= 0);
        REQUIRE(H5Adelete(file.get(), "scene.tangential_stiffness") >= 0);  // also from before friction
    }
    CHECK(read_job_record(path).spec.scene.contact_law == ContactLaw::linear);
    CHECK(read_job_record(path).spec.scene.dispersity == 0.0);
    CHECK(read_job_record(path).spec.scene.tangential_stiffness == 2.0 / 7.0);
    // A Hertz record whose law was taken away no longer matches its checksum.
    o.spec.scene.contact_law = ContactLaw::hertz;
    write_job_record(path, o);
    {
        h5::Handle file(H5Fopen(path.c_str(), H5F_ACC_RDWR, H5P_DEFAULT), H5Fclose);
        REQUIRE(H5Adelete(file.get(), "scene.contact_law") >= 0);
    }
    CHECK_THROWS_WITH(read_job_record(path), doctest::Contains("checksum mismatch"));
}

TEST_CASE("job record: the checksum of a job with every new field at its default is the one records had before them") {
    // Pinned: computed by vibroshear at 45ea51c (before friction, Hertz and dispersity)
    // for this outcome. A field added to the record enters the checksum only away from
    // its default, or every record written before it would fail its check on resume.
    JobOutcome o;
    o.steps = 12345;
    o.series.t = {0.05, 0.1};
    o.series.mu = {0.2, 0.21};
    CHECK(job_record_checksum(o) == 12466413328736849205ULL);
    o.spec.scene.friction = 0.5;  // a frictional job has its own
    CHECK(job_record_checksum(o) != 12466413328736849205ULL);
}

TEST_CASE("job record: a file that is not one is refused by name") {
    const fs::path path = scratch("not_a_record.h5");
    { h5::File f = h5::File::create(path); }
    CHECK_THROWS_WITH(read_job_record(path), doctest::Contains("not_a_record.h5 is not a vibroshear job record"));
    CHECK_THROWS_WITH(read_job_record(scratch("no_record.h5")), doctest::Contains("no_record.h5"));
}

// ---- the results file, on the hand-built sweep of sample_results.hpp ----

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
