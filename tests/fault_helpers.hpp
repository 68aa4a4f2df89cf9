// Helpers of the fault tests (tests/test_faults_*.cpp): a scratch folder per test case,
// configs/tiny.json as JSON and with a value replaced, the message a config is refused
// with, and the files of a folder.
#pragma once

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <string>
#include <system_error>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "cli_helpers.hpp"
#include "config_helpers.hpp"

namespace vibroshear::testing::fault_tests {

inline std::filesystem::path scratch(const std::string& name) { return scratch_folder("faults_" + name); }

inline nlohmann::json tiny() { return nlohmann::json::parse(std::ifstream(source_dir / "configs" / "tiny.json")); }

// The message of the ConfigError that parsing j throws ("" when it parses).
inline std::string config_error(const nlohmann::json& j) { return error_of(j); }

// j with the value at a JSON pointer replaced.
inline nlohmann::json with(nlohmann::json j, const std::string& pointer, const nlohmann::json& value) {
    return with_value(std::move(j), pointer, value);
}

// The files of a folder, sorted (none if it does not exist).
inline std::vector<std::filesystem::path> files_in(const std::filesystem::path& dir) {
    std::vector<std::filesystem::path> out;
    std::error_code ec;
    for (const auto& e : std::filesystem::directory_iterator(dir, ec)) out.push_back(e.path());
    std::sort(out.begin(), out.end());
    return out;
}

}  // namespace vibroshear::testing::fault_tests
