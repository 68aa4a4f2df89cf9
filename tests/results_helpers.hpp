// Helpers of the HDF5 layer's tests (tests/test_h5.cpp, tests/test_job_record.cpp,
// tests/test_results_file.cpp, tests/test_export.cpp): a fresh path per test case, doubles
// compared bit for bit, a file read whole.
#pragma once

#include <bit>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

namespace vibroshear::testing::results_tests {

// A fresh path per test case (ctest may run cases in parallel).
inline std::filesystem::path scratch(const std::string& name) {
    const std::filesystem::path dir = std::filesystem::path(VIBROSHEAR_BINARY_DIR) / "tests" / "results_scratch";
    std::filesystem::create_directories(dir);
    std::filesystem::remove(dir / name);
    return dir / name;
}

inline bool same_bits(double a, double b) { return std::bit_cast<std::uint64_t>(a) == std::bit_cast<std::uint64_t>(b); }

inline std::string slurp(const std::filesystem::path& p) {
    std::ifstream in(p);
    std::stringstream s;
    s << in.rdbuf();
    return s.str();
}

}  // namespace vibroshear::testing::results_tests
