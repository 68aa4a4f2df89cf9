// Helpers of the config tests (tests/test_config*.cpp, tests/test_adaptive.cpp); error_of
// and with_value serve the fault tests too (tests/fault_helpers.hpp).
#pragma once

#include <string>
#include <utility>

#include <nlohmann/json.hpp>

#include "sweep/config/config.hpp"

namespace vibroshear::testing {

// The message of the ConfigError that parsing j throws ("" when it parses).
inline std::string error_of(const nlohmann::json& j) {
    try {
        parse_config(j);
    } catch (const ConfigError& e) {
        return e.what();
    }
    return "";
}

// j with the value at a JSON pointer replaced.
inline nlohmann::json with_value(nlohmann::json j, const std::string& pointer, const nlohmann::json& value) {
    j[nlohmann::json::json_pointer(pointer)] = value;
    return j;
}

}  // namespace vibroshear::testing

// The config the tests of tests/test_config*.cpp start from.
namespace vibroshear::testing::config_tests {

// A grid of one state point (p = 1, f = 0, A = 0), every other key at its default.
inline nlohmann::json minimal() {
    return nlohmann::json::parse(R"({"grid": {"pressure": [1], "frequency": [0], "amplitude": [0]}})");
}

// minimal() (or j) with the value at a JSON pointer replaced.
inline nlohmann::json with(const std::string& pointer, const nlohmann::json& value, nlohmann::json j = minimal()) {
    return with_value(std::move(j), pointer, value);
}

}  // namespace vibroshear::testing::config_tests
