// A sweep end to end through the real executable: its file passes the schema, export
// writes the table and the figures draw; snapshots as extended XYZ; the energy account;
// replicas and setting axes in /points and /phase_diagram; a failing job recorded while
// the others carry on; the dilated start.
#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <numbers>
#include <sstream>
#include <string>
#include <vector>

#include "sweep/io/h5.hpp"
#include "sweep/run/job_runner.hpp"
#include "sweep/run/snapshot.hpp"

#include "cli_helpers.hpp"
#include "sweep_helpers.hpp"

namespace fs = std::filesystem;
using namespace vibroshear;

using namespace vibroshear::testing;
using namespace vibroshear::testing::sweep_tests;

TEST_CASE("a tiny sweep runs end to end - its file passes the schema - export writes the table") {
    const fs::path dir = scratch("end_to_end");
    const fs::path out = dir / "tiny.h5";
    const Run r = run({"sweep", (source_dir / "configs" / "tiny.json").string(), "--out", out.string()}, dir);
    CAPTURE(r.err);
    REQUIRE(r.status == 0);
    CHECK(r.err.find("6 of 6 jobs finished") != std::string::npos);
    const int rc = std::system((python_module("validate") + " " +
                                out.string() + " > " + (dir / "validate.txt").string() + " 2>&1")
                                   .c_str());
    CAPTURE(slurp(dir / "validate.txt"));
    CHECK(rc == 0);
    const Run e = run({"export", out.string(), "--csv", (dir / "table.csv").string()}, dir);
    REQUIRE(e.status == 0);
    std::istringstream csv(slurp(dir / "table.csv"));
    std::string header, line;
    std::getline(csv, header);
    CHECK(header.rfind("p,f,A,u,Gamma,mu,mu_err,mu0,phase", 0) == 0);
    int rows = 0;
    while (std::getline(csv, line)) ++rows;
    CHECK(rows == 6);
    // --csv - writes the same table to standard output, and no file named "-"
    const Run piped = run({"export", out.string(), "--csv", "-"}, dir);
    REQUIRE(piped.status == 0);
    CHECK(piped.err == slurp(dir / "table.csv"));
    CHECK_FALSE(fs::exists(fs::current_path() / "-"));  // where a file named "-" would land
    // Every figure, drawn from this sweep's file by the one figure command.
    const fs::path figures = dir / "figures";
    const int plotted = std::system((python_module("plot") + " " +
                                     out.string() + " --out " + figures.string() + " > " +
                                     (dir / "plot.txt").string() + " 2>&1")
                                        .c_str());
    CAPTURE(slurp(dir / "plot.txt"));
    CHECK(plotted == 0);
    for (const char* png : {"mu_vs_u.png", "mu_ratio_vs_gamma.png", "sigmaH_vs_gamma.png", "phase_diagram.png",
                            "H_histograms.png"}) {
        CAPTURE(png);
        CHECK(fs::exists(figures / png));
        if (fs::exists(figures / png)) CHECK(fs::file_size(figures / png) > 10000);
    }
    CHECK(r.err.find("measured phase agrees with the predicted one (the study's eqs. 2-3, docs/model.md (3.6)-(3.7)) for") != std::string::npos);
    // Running the same command again on the finished file changes nothing.
    const auto before = contents(out);
    const Run again = run({"sweep", (source_dir / "configs" / "tiny.json").string(), "--out", out.string()}, dir);
    CHECK(again.status == 0);
    CHECK(again.err.find("6 from an earlier run") != std::string::npos);
    check_same(before, contents(out));
}

TEST_CASE("snapshots asked for are written as extended XYZ and render like Fig. 1") {
    const fs::path dir = scratch("snapshots");
    const fs::path config = write_config(dir, [](nlohmann::json& j) {
        j["output"]["snapshots"] = {0.0, 2.0};
        j["grid"]["pressure"] = {1};
        j["grid"]["amplitude"] = {1};
    });
    const fs::path out = dir / "s.h5";
    REQUIRE(run({"sweep", config.string(), "--out", out.string()}, dir).status == 0);
    // One trajectory per job, named by its point, with a frame per time.
    std::vector<std::string> snaps;
    for (const auto& e : fs::directory_iterator(snapshot_folder(out))) snaps.push_back(e.path().filename().string());
    std::sort(snaps.begin(), snaps.end());
    CHECK(snaps == std::vector<std::string>{"p1_f0.5_A1_r0.xyz", "p1_f0_A0_r0.xyz"});
    REQUIRE(!snaps.empty());
    std::ifstream in(snapshot_folder(out) / snaps.front());
    std::string count, header, line;
    std::getline(in, count);
    std::getline(in, header);
    CHECK(std::stoi(count) == 150 + 2 * 36);
    CHECK(header.find("Properties=species:S:1:pos:R:3:radius:R:1:velo:R:3") != std::string::npos);
    CHECK(header.find(" Origin=\"0 0 ") != std::string::npos);
    CHECK(header.find(" Time=0 ") != std::string::npos);
    CHECK(header.find("species_roles=\"Si grain, B vibrating plane (bottom), Ti shearing plane (top)\"") !=
          std::string::npos);
    int frames = 1;
    while (std::getline(in, line))
        if (line == count) ++frames;
    CHECK(frames == 2);
    // A time past the window is refused by check (and by sweep), naming the key and value.
    const fs::path late = write_config(dir, [](nlohmann::json& j) { j["output"]["snapshots"] = {1.0, 4.5}; }, "late.json");
    const Run refused = run({"check", late.string()}, dir);
    CAPTURE(refused.err);
    CHECK(refused.status == 1);
    CHECK(refused.err.find("output.snapshots[1]: 4.5 d/V is past the production window of p=1 f=0 A=0 (3.98") !=
          std::string::npos);
    CHECK(run({"sweep", late.string(), "--out", (dir / "late.h5").string()}, dir).status == 1);
    CHECK_FALSE(fs::exists(dir / "late.h5.journal"));
    const int rc = std::system((python_module("render_snapshot") + " " +
                                (snapshot_folder(out) / snaps.front()).string() + " --out " + (dir / "snap.png").string() + " > " +
                                (dir / "render.txt").string() + " 2>&1")
                                   .c_str());
    CAPTURE(slurp(dir / "render.txt"));
    CHECK(rc == 0);
    CHECK(fs::exists(dir / "snap.png"));
}

TEST_CASE("output.energy: each job's balance closes to 0.2 %, the rest of the file is bit for bit the one without it") {
    const fs::path dir = scratch("energy");
    const fs::path with = write_config(dir, [](nlohmann::json& j) { j["output"]["energy"] = true; });
    const Run on = run({"sweep", with.string(), "--out", (dir / "on.h5").string()}, dir);
    CAPTURE(on.err);
    REQUIRE(on.status == 0);
    const Run off = run({"sweep", (source_dir / "configs" / "tiny.json").string(), "--out", (dir / "off.h5").string()}, dir);
    REQUIRE(off.status == 0);
    const int rc = std::system((python_module("validate") + " " +
                                (dir / "on.h5").string() + " > " + (dir / "validate.txt").string() + " 2>&1")
                                   .c_str());
    CAPTURE(slurp(dir / "validate.txt"));
    CHECK(rc == 0);
    auto a = contents(dir / "on.h5");
    const auto b = contents(dir / "off.h5");
    {
        const h5::File f = h5::File::open_read(dir / "on.h5");
        const h5::Group g = f.open_group("jobs");
        const auto error = g.open_dataset("energy_balance_error").read<double>();
        const auto in = g.open_dataset("energy_in").read<double>();
        const auto dissipated = g.open_dataset("energy_dissipated").read<double>();
        REQUIRE(error.size() == 6);
        for (std::size_t i = 0; i < error.size(); ++i) {
            CAPTURE(i);
            CAPTURE(error[i]);
            CHECK(std::abs(error[i]) < 0.002);  // 0.06 to 0.10 % (t_c/50)
            CHECK(in[i] > 0.0);
            CHECK(dissipated[i] > 0.0);
        }
        const auto names = h5::File::open_read(dir / "off.h5").open_group("jobs").members();
        CHECK(std::find(names.begin(), names.end(), "energy_in") == names.end());  // nothing written unless asked
    }
    for (auto it = a.begin(); it != a.end();)
        it = it->first.starts_with("/jobs/energy_") && it->first != "/jobs/energy_penalty" ? a.erase(it) : std::next(it);
    check_same(a, b);
}

TEST_CASE("replicas: independent runs of each state point, combined in /points - replica 0 is the lone run") {
    const fs::path dir = scratch("replicas");
    const fs::path one = write_config(dir, [](nlohmann::json& j) { j["grid"]["amplitude"] = {1}; });
    const fs::path cfg_one = dir / "one.json";
    fs::rename(one, cfg_one);
    const fs::path three = write_config(dir, [](nlohmann::json& j) {
        j["grid"]["amplitude"] = {1};
        j["run"]["replicas"] = 3;
    });
    const Run a = run({"sweep", cfg_one.string(), "--out", (dir / "one.h5").string()}, dir);
    const Run b = run({"sweep", three.string(), "--out", (dir / "three.h5").string()}, dir);
    CAPTURE(b.err);
    REQUIRE(a.status == 0);
    REQUIRE(b.status == 0);
    CHECK(b.err.find("12 of 12 jobs finished") != std::string::npos);  // 2 p x (1 + 1) points x 3

    const h5::File f1 = h5::File::open_read(dir / "one.h5");
    const h5::File f3 = h5::File::open_read(dir / "three.h5");
    const h5::Group j1 = f1.open_group("jobs"), j3 = f3.open_group("jobs"), pts = f3.open_group("points");
    const auto ids1 = j1.open_dataset("id").read<std::uint64_t>();
    const auto ids3 = j3.open_dataset("id").read<std::uint64_t>();
    const auto replica = j3.open_dataset("replica").read<std::int64_t>();
    const auto point = j3.open_dataset("point").read<std::int64_t>();
    const auto seeds = j3.open_dataset("seed").read<std::uint64_t>();
    const auto mu1 = j1.open_dataset("mu").read<double>();
    const auto mu3 = j3.open_dataset("mu").read<double>();
    REQUIRE(ids3.size() == 12);
    REQUIRE(ids1.size() == 4);
    for (std::size_t i = 0; i < 12; ++i) {
        CAPTURE(i);
        CHECK(replica[i] == static_cast<std::int64_t>(i % 3));
        CHECK(point[i] == static_cast<std::int64_t>(i / 3));
        // replica 0 is the job of the sweep without replicas, bit for bit
        if (i % 3 == 0) {
            CHECK(ids3[i] == ids1[i / 3]);
            CHECK(std::memcmp(&mu3[i], &mu1[i / 3], sizeof(double)) == 0);
        } else {
            CHECK(ids3[i] != ids3[i - 1]);
            CHECK(seeds[i] != seeds[i - 1]);
            CHECK(mu3[i] != mu3[i - 1]);  // another placement, another run
        }
    }
    // /points: the mean of its replicas, their spread, an error at least the spread's
    const auto mu = pts.open_dataset("mu").read<double>();
    const auto err = pts.open_dataset("mu_err").read<double>();
    const auto spread = pts.open_dataset("mu_spread").read<double>();
    const auto n = pts.open_dataset("n_replicas").read<std::int64_t>();
    REQUIRE(mu.size() == 4);
    for (std::size_t k = 0; k < 4; ++k) {
        CAPTURE(k);
        const double m = (mu3[3 * k] + mu3[3 * k + 1] + mu3[3 * k + 2]) / 3;
        double ss = 0;
        for (int r = 0; r < 3; ++r) ss += (mu3[3 * k + r] - m) * (mu3[3 * k + r] - m);
        CHECK(mu[k] == doctest::Approx(m).epsilon(1e-14));
        CHECK(spread[k] == doctest::Approx(std::sqrt(ss / 2)).epsilon(1e-12));
        CHECK(err[k] >= spread[k] / std::sqrt(3.0) * (1 - 1e-12));
        CHECK(n[k] == 3);
    }
    // the points table exports one row per point
    const Run e = run({"export", (dir / "three.h5").string(), "--csv", (dir / "points.csv").string(), "--points"}, dir);
    REQUIRE(e.status == 0);
    std::istringstream csv(slurp(dir / "points.csv"));
    std::string line;
    int rows = -1;
    while (std::getline(csv, line)) ++rows;
    CHECK(rows == 4);

    // Raising run.replicas on a finished sweep reuses its runs and adds the others: the
    // file is then that of the sweep run with 3 replicas from the start; lowering it
    // again gives back the first file.
    const auto first = contents(dir / "one.h5");
    fs::copy_file(dir / "one.h5", dir / "grown.h5");
    fs::copy(dir / "one.h5.journal", dir / "grown.h5.journal", fs::copy_options::recursive);
    const Run grown = run({"sweep", three.string(), "--out", (dir / "grown.h5").string()}, dir);
    CAPTURE(grown.err);
    REQUIRE(grown.status == 0);
    CHECK(grown.err.find("config changes that keep every finished job (run.reference_replicas: 1 -> 3; run.replicas: 1 -> 3): 4 finished jobs reused, 8 jobs to run") != std::string::npos);
    check_same(contents(dir / "three.h5"), contents(dir / "grown.h5"));
    const Run shrunk = run({"sweep", cfg_one.string(), "--out", (dir / "grown.h5").string()}, dir);
    CAPTURE(shrunk.err);
    REQUIRE(shrunk.status == 0);
    CHECK(shrunk.err.find("config changes that keep every finished job (run.reference_replicas: 3 -> 1; run.replicas: 3 -> 1): 4 finished jobs reused, 0 jobs to run") != std::string::npos);
    check_same(first, contents(dir / "grown.h5"));
}

TEST_CASE("setting axes: each combination its own points and reference, a leading dimension of the phase diagram") {
    const fs::path dir = scratch("settings");
    const fs::path config = write_config(dir, [](nlohmann::json& j) {
        j["scene"]["dt_fraction"] = {0.02, 0.03};
        j["grid"]["amplitude"] = {1};
    });
    const Run r = run({"sweep", config.string(), "--out", (dir / "s.h5").string()}, dir);
    CAPTURE(r.err);
    REQUIRE(r.status == 0);
    const h5::File f = h5::File::open_read(dir / "s.h5");
    const h5::Group pts = f.open_group("points"), g = f.open_group("phase_diagram");
    const auto dtf = pts.open_dataset("dt_fraction").read<double>();
    const auto mu = pts.open_dataset("mu").read<double>();
    const auto mu0 = pts.open_dataset("mu0").read<double>();
    REQUIRE(dtf.size() == 8);  // 2 settings x 2 pressures x (reference + 1)
    CHECK(dtf == std::vector<double>{0.02, 0.02, 0.02, 0.02, 0.03, 0.03, 0.03, 0.03});
    // each vibrated point's mu0 is the reference of its own settings and pressure
    CHECK(mu0[1] == mu[0]);
    CHECK(mu0[3] == mu[2]);
    CHECK(mu0[5] == mu[4]);
    CHECK(mu0[7] == mu[6]);
    CHECK(mu[0] != mu[4]);  // another time step, another run
    CHECK(g.open_dataset("dt_fraction").read<double>() == std::vector<double>{0.02, 0.03});
    CHECK(g.open_dataset("mu").dims() == std::vector<hsize_t>{2, 2, 1, 1});
    CHECK(g.open_dataset("mu0").dims() == std::vector<hsize_t>{2, 2});
    const auto grid_mu = g.open_dataset("mu").read<double>();
    CHECK(grid_mu[0] == mu[1]);  // dt 0.02, p = 1
    CHECK(grid_mu[3] == mu[7]);  // dt 0.03, p = 4
    CHECK(g.open_dataset("mu").is_attached(g.open_dataset("dt_fraction"), 0));
    CHECK(g.open_dataset("mu").is_attached(g.open_dataset("A"), 3));
}

TEST_CASE("a job that fails is recorded with its reason and the sweep carries on") {
    const fs::path dir = scratch("failure");
    const fs::path out = dir / "s.h5";
    // So soft at p = 4 that overlaps pass the bound; p = 1 is fine with stiffness 1e3.
    const fs::path config = write_config(dir, [](nlohmann::json& j) {
        j["scene"]["stiffness"] = 1e3;
        j["grid"]["pressure"] = {1, 4};
        j["scene"]["restitution"] = 0.9;
        j["grid"]["amplitude"] = {0.5, 30};
        j["grid"]["frequency"] = {1.0};
    });
    const Run r = run({"sweep", config.string(), "--out", out.string()}, dir);
    CAPTURE(r.err);
    CHECK(r.status == 2);
    CHECK(r.err.find("failed") != std::string::npos);
    CHECK(r.err.find("A=30") != std::string::npos);
    const h5::File f = h5::File::open_read(out);
    const auto status = f.open_group("jobs").open_dataset("status").read_enum();
    const auto reasons = f.open_group("jobs").open_dataset("status_reason").read_strings();
    int failed = 0, finished = 0;
    for (std::size_t k = 0; k < status.size(); ++k) {
        if (status[k] == 2) {
            ++failed;
            CHECK(!reasons[k].empty());
        } else {
            ++finished;
        }
    }
    CHECK(failed >= 1);
    CHECK(finished >= 4);
}

TEST_CASE("run.start dilated: the placement with random velocities of the vibration's speed, no net momentum, seeded") {
    SceneParams p;
    p.particles = 400;
    p.wall_nx = 10;
    p.wall_ny = 8;
    p.stiffness = 1e3;
    p.pressure = 1;
    p.frequency = 1.0;
    p.amplitude = 0.5;  // u = pi
    System a(make_scene(p));
    const std::vector<double> x0(a.x().begin(), a.x().end());
    start_dilated(a, 42);
    double sum_sq = 0, mx = 0, my = 0, mz = 0;
    for (int i = 0; i < a.size(); ++i) {
        sum_sq += a.vx()[i] * a.vx()[i] + a.vy()[i] * a.vy()[i] + a.vz()[i] * a.vz()[i];
        mx += a.vx()[i], my += a.vy()[i], mz += a.vz()[i];
    }
    const double rms = std::sqrt(sum_sq / (3.0 * a.size()));
    CHECK(rms == doctest::Approx(std::numbers::pi).epsilon(0.1));
    CHECK(std::abs(mx) < 1e-9);
    CHECK(std::abs(my) < 1e-9);
    CHECK(std::abs(mz) < 1e-9);
    CHECK(std::equal(x0.begin(), x0.end(), a.x().begin()));  // the placement is kept
    // The same seed gives the same velocities; another seed others.
    System b(make_scene(p)), c(make_scene(p));
    start_dilated(b, 42);
    start_dilated(c, 43);
    CHECK(std::equal(a.vx().begin(), a.vx().end(), b.vx().begin()));
    CHECK_FALSE(std::equal(a.vx().begin(), a.vx().end(), c.vx().begin()));
    // A dilated sweep runs end to end and records its start in /jobs and /points.
    const fs::path dir = scratch("dilated");
    const fs::path config = write_config(dir, [](nlohmann::json& j) { j["run"]["start"] = "dilated"; });
    const Run r = run({"sweep", config.string(), "--out", (dir / "d.h5").string(), "--threads", "2"}, dir);
    CAPTURE(r.err);
    REQUIRE(r.status == 0);
    const auto got = contents(dir / "d.h5");
    CHECK(got.at("/jobs/start").find("dense") == std::string::npos);
    CHECK(got.at("/points/start").rfind("dilated;", 0) == 0);
}
