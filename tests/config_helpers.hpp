// Helpers of the config tests (tests/test_config.cpp, tests/test_adaptive.cpp).
#pragma once

#include <string>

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
