// Helpers of the sweep tests (tests/test_sweep_*.cpp): a scratch folder per test case,
// two outcomes of one job compared bit for bit, and a sweep killed with SIGKILL at
// random moments.
#pragma once

#include <doctest/doctest.h>

#include <signal.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <initializer_list>
#include <random>
#include <string>
#include <system_error>
#include <thread>

#include "sweep/config/job.hpp"

#include "cli_helpers.hpp"

namespace vibroshear::testing::sweep_tests {

inline std::filesystem::path scratch(const std::string& name) { return scratch_folder(name); }

// Two outcomes of one job the same, bit for bit: how it ended, its window, every series.
inline void check_same_outcome(const JobOutcome& a, const JobOutcome& b) {
    CHECK(a.steps == b.steps);
    CHECK(a.failed == b.failed);
    CHECK(a.max_overlap == b.max_overlap);
    CHECK(a.window == b.window);
    CHECK(a.production_stop == b.production_stop);
    CHECK(a.series.t == b.series.t);
    CHECK(a.series.H == b.series.H);
    CHECK(a.series.mu == b.series.mu);
    CHECK(a.series.Fz_top == b.series.Fz_top);
    CHECK(a.series.Fz_bottom == b.series.Fz_bottom);
    CHECK(a.series.power == b.series.power);
    CHECK(a.series.max_overlap == b.series.max_overlap);
}

// The newest write time of the files in the given folders of a journal (or the epoch): a
// kill waits until a run has written one more, so that it lands inside the sweep however
// slow or fast the machine is.
inline std::filesystem::file_time_type newest_write(const std::filesystem::path& journal,
                                                    std::initializer_list<const char*> folders) {
    auto t = std::filesystem::file_time_type::min();
    std::error_code ec;
    for (const char* sub : folders)
        for (const auto& e : std::filesystem::directory_iterator(journal / sub, ec)) {
            const auto when = std::filesystem::last_write_time(e.path(), ec);  // a temporary may vanish meanwhile
            if (!ec) t = std::max(t, when);
        }
    return t;
}

// Runs `vibroshear sweep config --out out` `attempts` times, each killed with SIGKILL a
// random 0 .. max_ms ms after it has written one more file into the journal's `folders`;
// how many of the kills landed (a run that ended first is not counted).
inline int kill_at_random(const std::filesystem::path& config, const std::filesystem::path& out,
                          const std::filesystem::path& dir, std::initializer_list<const char*> folders, int attempts,
                          int max_ms) {
    const std::filesystem::path journal = std::filesystem::path(out.string() + ".journal");
    std::mt19937 rng(std::random_device{}());
    std::uniform_int_distribution<int> delay_ms(0, max_ms);
    int kills = 0;
    for (int attempt = 0; attempt < attempts; ++attempt) {
        const auto before = newest_write(journal, folders);
        const pid_t pid = spawn({"sweep", config.string(), "--out", out.string()}, dir / "killed.txt");
        for (int waited = 0; waited < 60000 && newest_write(journal, folders) <= before; waited += 5)
            std::this_thread::sleep_for(std::chrono::milliseconds(5));
        const int ms = delay_ms(rng);
        std::this_thread::sleep_for(std::chrono::milliseconds(ms));
        if (::kill(pid, SIGKILL) == 0 && wait_for(pid) == -SIGKILL) {
            ++kills;
            MESSAGE("killed " << ms << " ms after a new file in the journal");
        } else {
            wait_for(pid);
        }
    }
    return kills;
}

}  // namespace vibroshear::testing::sweep_tests
