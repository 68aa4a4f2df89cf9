// A job resumed from its checkpoints ends bit for bit as the job run straight through:
// whatever run.checkpoint_interval, frictional, Hertz with size dispersity, from a
// checkpoint of the format before the diameters, and with its energy account.
#include <doctest/doctest.h>

#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <optional>
#include <string>
#include <vector>

#include "sweep/run/checkpoint.hpp"
#include "sweep/config/config.hpp"
#include "sweep/plan/grid.hpp"
#include "sweep/run/job_runner.hpp"

#include "cli_helpers.hpp"
#include "sweep_helpers.hpp"

namespace fs = std::filesystem;
using namespace vibroshear;

using namespace vibroshear::testing;
using namespace vibroshear::testing::sweep_tests;

namespace {

// A job resumed from its first, middle and last checkpoint, each through a checkpoint
// file, ends bit for bit as the job run straight through. Returns the checkpoints.
std::vector<JobCheckpoint> check_resumes_bit_for_bit(const JobSpec& job, const std::string& file_name) {
    const auto straight = run_job(job, std::nullopt, {});
    REQUIRE(straight);
    std::vector<JobCheckpoint> checkpoints;
    JobHooks hooks;
    hooks.checkpoint = [&](const JobCheckpoint& c) { checkpoints.push_back(c); };
    REQUIRE(run_job(job, std::nullopt, hooks));
    REQUIRE(checkpoints.size() >= 3);
    for (std::size_t k : {std::size_t{0}, checkpoints.size() / 2, checkpoints.size() - 1}) {
        const auto fs_path = fs::path(VIBROSHEAR_BINARY_DIR) / "tests" / "scratch" / file_name;
        fs::create_directories(fs_path.parent_path());
        write_checkpoint(fs_path, checkpoints[k]);
        const auto resumed = run_job(job, read_checkpoint(fs_path), {});
        REQUIRE(resumed);
        CAPTURE(k);
        CHECK(resumed->steps == straight->steps);
        CHECK(resumed->series.mu == straight->series.mu);
        CHECK(resumed->series.H == straight->series.H);
        CHECK(resumed->series.power == straight->series.power);
        CHECK(resumed->series.t == straight->series.t);
    }
    return checkpoints;
}

}  // namespace

TEST_CASE("a job continued from a checkpoint ends bit for bit as one run straight through") {
    SweepConfig config = load_config(source_dir / "configs" / "tiny.json");
    check_resumes_bit_for_bit(expand_grid(config).back(), "checkpoint.bin");
}

TEST_CASE("a frictional job continued from a checkpoint file ends bit for bit as one run straight through") {
    SweepConfig config = load_config(source_dir / "configs" / "tiny.json");
    config.scene.friction = 0.5;
    const JobSpec job = expand_grid(config).back();
    REQUIRE(job.scene.friction == 0.5);
    const auto checkpoints = check_resumes_bit_for_bit(job, "frictional_checkpoint.bin");
    CHECK(!checkpoints[checkpoints.size() / 2].state.history_key.empty());  // the histories went through the file
}

TEST_CASE("a kicked job (the vibration restarted at the window's start) resumed from its checkpoints is the job run straight through") {
    SweepConfig config = load_config(source_dir / "configs" / "tiny.json");
    config.run.start = StartKind::kicked;
    config.run.transient = 2.3;  // not whole periods (f = 0.5): the restart kicks the plane
    const JobSpec job = expand_grid(config).back();
    REQUIRE(job.run.start == StartKind::kicked);
    check_resumes_bit_for_bit(job, "kicked_checkpoint.bin");
    // The kick changes the window, not the transient: the same job started dense (another
    // identity, the same seed) runs the same transient and another window.
    JobSpec dense = job;
    dense.run.start = StartKind::dense;
    const auto k = run_job(job, std::nullopt, {}), d = run_job(dense, std::nullopt, {});
    REQUIRE(k);
    REQUIRE(d);
    CHECK(k->steps == d->steps);
    CHECK(k->series.mu != d->series.mu);
}

TEST_CASE("a job's results do not depend on run.checkpoint_interval, resumed or not") {
    // The same jobs (same identity and seed: checkpoint_interval stays in the identity,
    // so two sweeps differing in it differ in their seeds) run with a checkpoint every
    // 1 d/V and every 0.3 d/V, and resumed from the 0.3 d/V checkpoints: one outcome.
    const SweepConfig config = load_config(source_dir / "configs" / "tiny.json");
    REQUIRE(config.run.checkpoint_interval == 1.0);
    const auto jobs = expand_grid(config);
    const fs::path file = scratch("checkpoint_interval") / "checkpoint.bin";
    for (const std::size_t index : {std::size_t{0}, jobs.size() - 1}) {
        CAPTURE(index);
        const JobSpec& every_1 = jobs[index];
        JobSpec every_03 = every_1;
        every_03.run.checkpoint_interval = 0.3;
        const auto a = run_job(every_1, std::nullopt, {});
        std::vector<JobCheckpoint> checkpoints;
        JobHooks hooks;
        hooks.checkpoint = [&](const JobCheckpoint& c) { checkpoints.push_back(c); };
        const auto b = run_job(every_03, std::nullopt, hooks);
        REQUIRE(a);
        REQUIRE(b);
        check_same_outcome(*a, *b);
        REQUIRE(checkpoints.size() >= 15);
        for (const std::size_t k : {std::size_t{1}, checkpoints.size() / 2, checkpoints.size() - 2}) {
            CAPTURE(k);
            write_checkpoint(file, checkpoints[k]);
            const auto resumed = run_job(every_03, read_checkpoint(file), {});
            REQUIRE(resumed);
            check_same_outcome(*a, *resumed);
        }
    }
}

TEST_CASE("a Hertz job with size dispersity resumed from its checkpoint files is the job run straight through") {
    SweepConfig config = load_config(source_dir / "configs" / "tiny.json");
    config.scene.contact_law = ContactLaw::hertz;
    config.scene.dispersity = 0.4;
    const JobSpec job = expand_grid(config).back();
    std::vector<JobCheckpoint> checkpoints;
    JobHooks hooks;
    hooks.energy = true;
    hooks.checkpoint = [&](const JobCheckpoint& c) { checkpoints.push_back(c); };
    const auto straight = run_job(job, std::nullopt, hooks);
    REQUIRE(straight);
    CHECK(!straight->failed);
    CHECK(std::abs(straight->energy.balance_error()) < 0.01);
    REQUIRE(checkpoints.size() >= 3);
    CHECK(checkpoints[0].state.diameter.size() == static_cast<std::size_t>(config.scene.particles));
    const fs::path file = scratch("hertz_dispersed") / "checkpoint.bin";
    hooks.checkpoint = nullptr;
    for (const std::size_t k : {std::size_t{0}, checkpoints.size() - 1}) {
        CAPTURE(k);
        write_checkpoint(file, checkpoints[k]);
        CHECK(read_checkpoint(file)->state.diameter == checkpoints[k].state.diameter);
        const auto resumed = run_job(job, read_checkpoint(file), hooks);
        REQUIRE(resumed);
        check_same_outcome(*straight, *resumed);
        CHECK(resumed->energy.dissipated == straight->energy.dissipated);
    }
}

TEST_CASE("a checkpoint of format 04 (before the diameters) still resumes a job without dispersity") {
    const SweepConfig config = load_config(source_dir / "configs" / "tiny.json");
    const JobSpec job = expand_grid(config).back();
    std::vector<JobCheckpoint> checkpoints;
    JobHooks hooks;
    hooks.checkpoint = [&](const JobCheckpoint& c) { checkpoints.push_back(c); };
    const auto straight = run_job(job, std::nullopt, hooks);
    REQUIRE(straight);
    REQUIRE(checkpoints.size() >= 2);
    const fs::path file = scratch("checkpoint_04") / "checkpoint.bin";
    write_checkpoint(file, checkpoints[checkpoints.size() / 2]);
    // As format 04 wrote it: its magic, no diameter array (an empty one is its length,
    // 8 bytes of zero, before the trailing checksum), and the checksum of those bytes.
    std::string bytes;
    {
        std::ifstream in(file, std::ios::binary);
        bytes.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
    }
    REQUIRE(bytes.size() > 24);
    REQUIRE(bytes.compare(0, 8, "VSCKPT05") == 0);
    REQUIRE(bytes.compare(bytes.size() - 16, 8, std::string(8, '\0')) == 0);
    bytes[7] = '4';
    bytes.erase(bytes.size() - 16);
    std::uint64_t h = 0xcbf29ce484222325ULL;
    for (const char c : bytes) {
        h ^= static_cast<unsigned char>(c);
        h *= 0x100000001b3ULL;
    }
    bytes.append(reinterpret_cast<const char*>(&h), sizeof h);
    {
        std::ofstream out(file, std::ios::binary | std::ios::trunc);
        out << bytes;
    }
    const auto old = read_checkpoint(file);
    REQUIRE(old);
    CHECK(old->state.diameter.empty());
    const auto resumed = run_job(job, old, {});
    REQUIRE(resumed);
    check_same_outcome(*straight, *resumed);
}

TEST_CASE("the energy account of a job resumed from a checkpoint is that of the job run straight through") {
    const SweepConfig config = load_config(source_dir / "configs" / "tiny.json");
    const JobSpec job = expand_grid(config).back();
    JobHooks hooks;
    hooks.energy = true;
    std::vector<JobCheckpoint> checkpoints;
    hooks.checkpoint = [&](const JobCheckpoint& c) { checkpoints.push_back(c); };
    const auto straight = run_job(job, std::nullopt, hooks);
    REQUIRE(straight);
    REQUIRE(straight->energy.on);
    CHECK(std::abs(straight->energy.balance_error()) < 0.01);
    const auto plain = run_job(job, std::nullopt, {});
    REQUIRE(plain);
    CHECK(!plain->energy.on);
    CHECK(plain->series.mu == straight->series.mu);
    const fs::path file = scratch("energy_resume") / "checkpoint.bin";
    hooks.checkpoint = nullptr;
    for (const std::size_t k : {std::size_t{0}, checkpoints.size() - 1}) {  // in the transient, in the window
        CAPTURE(k);
        write_checkpoint(file, checkpoints[k]);
        const auto resumed = run_job(job, read_checkpoint(file), hooks);
        REQUIRE(resumed);
        CHECK(resumed->energy.on);
        CHECK(resumed->energy.dissipated == straight->energy.dissipated);
        CHECK(resumed->energy.work_bottom == straight->energy.work_bottom);
        CHECK(resumed->energy.work_shear == straight->energy.work_shear);
        CHECK(resumed->energy.kinetic_change == straight->energy.kinetic_change);
        CHECK(resumed->energy.elastic_change == straight->energy.elastic_change);
    }
}
