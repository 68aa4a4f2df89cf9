// Job records (sweep/io/job_record.hpp): every field of an outcome reads back bitwise equal,
// records written before later fields read with their defaults, the checksum, and a file
// that is not a record refused by name.
#include <doctest/doctest.h>

#include <cmath>
#include <cstdint>
#include <filesystem>
#include <limits>
#include <string>

#include "sweep/plan/grid.hpp"
#include "sweep/io/h5.hpp"
#include "sweep/io/job_record.hpp"

#include "results_helpers.hpp"

using namespace vibroshear;
namespace fs = std::filesystem;
using namespace vibroshear::testing::results_tests;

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
