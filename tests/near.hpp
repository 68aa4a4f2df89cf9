// A relative check for tests, |value - expected| <= tolerance |expected|, shown with
// its numbers: CHECK(x == near(2.0, 0.15)). (doctest::Approx adds an absolute slack
// of epsilon, far too loose for small numbers such as error bars.)
#pragma once

#include <cmath>
#include <ostream>

namespace vibroshear::testing {

struct Near {
    double expected, tolerance;
};
inline Near near(double expected, double tolerance) { return {expected, tolerance}; }
inline bool operator==(double value, const Near& n) {
    return std::abs(value - n.expected) <= n.tolerance * std::abs(n.expected);
}
inline std::ostream& operator<<(std::ostream& os, const Near& n) {
    return os << n.expected << " (+- " << n.tolerance * 100 << " %)";
}

}  // namespace vibroshear::testing
