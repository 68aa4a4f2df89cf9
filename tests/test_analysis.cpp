// Derived physics against numbers worked out by hand (reduced units d = rho_p = V = 1).
#include <doctest/doctest.h>

#include <cmath>
#include <ostream>
#include <numbers>
#include <stdexcept>
#include <vector>

#include "sweep/stats/analysis.hpp"
#include "sweep/stats/statistics.hpp"

#include "near.hpp"

using namespace vibroshear;
using vibroshear::testing::near;

namespace {

constexpr double pi = std::numbers::pi;
}

TEST_CASE("u, Gamma, eps and the vibration power at p = 10, f = 0.5, A = 2, mu = 0.05, mu0 = 0.3") {
    const double p = 10, f = 0.5, A = 2, mu = 0.05, mu0 = 0.3, eta = 1;
    // 2 pi f = pi.  u = pi * 2 = 6.283185307.
    CHECK(velocity_amplitude(f, A) == near(6.283185307, 1e-9));
    // Gamma = A (2 pi f)^2 / p = 2 pi^2 / 10 = 2 * 9.869604401 / 10 = 1.973920880.
    CHECK(vibration_intensity(p, f, A) == near(1.973920880, 1e-9));
    // eps = mu/mu0                         = 0.05 / 0.3                    = 0.166666667
    //     + (1/mu0) pi^3 A^2 / (24 eta sqrt3 p)
    //                                      = 31.00627668 * 4 / (41.56921938 * 10) / 0.3
    //                                      = 1.240251067 / 41.56921938 / 0.3 = 0.994526788
    //     + (2/(mu0 pi)) pi A              = 2 * 2 / 0.3                   = 13.333333333
    //     - 1                                                          total 13.494526788
    CHECK(energy_penalty(mu, mu0, p, f, A, eta) == near(13.494526788, 1e-9));
    // With eta = 2 the inertial term halves: 13.494526788 - 0.497263394 = 12.997263394.
    CHECK(energy_penalty(mu, mu0, p, f, A, 2.0) == near(12.997263394, 1e-9));
    // At rest only mu/mu0 - 1 remains: 0.05/0.3 - 1 = -0.833333333.
    CHECK(energy_penalty(mu, mu0, p, 0.0, A, eta) == near(-0.833333333, 1e-9));
    CHECK(std::isnan(energy_penalty(mu, std::nan(""), p, f, A, eta)));
    // p (2/pi) (2 pi f) A Lx Ly = 10 * (2/pi) * pi * 2 * area = 40 area;
    // area = 240 sqrt(3)/2 = 207.8460969, so 8313.843876.
    const double area = 240 * std::sqrt(3.0) / 2;
    CHECK(vibration_power_estimate(p, f, A, area) == near(8313.843876, 1e-9));

    CHECK_THROWS_AS(vibration_intensity(0.0, f, A), std::invalid_argument);
    CHECK_THROWS_AS(energy_penalty(mu, mu0, p, f, A, 0.0), std::invalid_argument);
}

TEST_CASE("predicted boundaries of eqs. 2 and 3") {
    // eq. 2: u = sqrt(0.1 A p) = sqrt(0.1 * 2 * 10) = sqrt(2) = 1.414213562
    CHECK(weakening_onset_u(10, 2) == near(1.414213562, 1e-9));
    // eq. 3: u = sqrt(0.2 A p) = sqrt(4) = 2
    CHECK(independent_regime_u(10, 2) == near(2.0, 1e-12));
    // Both are Gamma = 0.1 and 0.2 written as speeds: Gamma(u = sqrt(0.1 A p)) = 0.1.
    const double f_onset = weakening_onset_u(10, 2) / (2 * pi * 2);
    CHECK(vibration_intensity(10, f_onset, 2) == near(0.1, 1e-12));
}

TEST_CASE("predicted phase on either side of each boundary") {
    // p = 10, A = 2: Gamma = 0.2 (2 pi f)^2, u = 2 (2 pi f); eq. 3 gives u = 2 < 10.
    CHECK(predicted_phase(10, 0.0, 2) == Phase::no_weakening);
    CHECK(predicted_phase(10, 0.10, 2) == Phase::no_weakening);  // Gamma = 0.0790
    CHECK(predicted_phase(10, 0.12, 2) == Phase::weakening);     // Gamma = 0.1137, u = 1.51
    CHECK(predicted_phase(10, 0.78, 2) == Phase::weakening);     // u = 9.80
    CHECK(predicted_phase(10, 0.81, 2) == Phase::superlubric);   // u = 10.18
    // p = 1000, A = 1: eq. 3 gives u = sqrt(200) = 14.14 > 10, Gamma = u^2 / 1000.
    CHECK(predicted_phase(1000, 12 / (2 * pi), 1) == Phase::weakening);    // u = 12, Gamma = 0.144
    CHECK(predicted_phase(1000, 15 / (2 * pi), 1) == Phase::superlubric);  // u = 15, Gamma = 0.225
    CHECK(predicted_phase(1000, 9 / (2 * pi), 1) == Phase::no_weakening);  // u = 9, Gamma = 0.081
}

// A phase input with the symmetric 95 % interval mu +- 1.96 mu_err.
PhaseInput input(double mu, double mu_err, double mu0, double mu0_err) {
    return {mu, mu_err, mu - 1.96 * mu_err, mu + 1.96 * mu_err, mu0, mu0_err};
}

TEST_CASE("measured phase from the interval, on either side of each rule") {
    const PhaseRule rule;  // superlubric below 0.01; weakening: mu/mu0 below 0.9 by 2 of its errors
    const double nan = std::nan("");
    // the whole interval below 0.01: superlubric, with or without a reference
    CHECK(classify_phase(input(0.005, 0.001, 0.3, 0.01), rule) == Phase::superlubric);
    CHECK(classify_phase(input(0.005, 0.001, nan, nan), rule) == Phase::superlubric);
    // the interval straddles 0.01: undetermined, whichever side the mean is on
    // (0.0073 +- 0.023 was once called superlubric)
    CHECK(classify_phase(input(0.0073, 0.023, 0.2, 0.01), rule) == Phase::undetermined);
    CHECK(classify_phase(input(0.011, 0.001, 0.3, 0.01), rule) == Phase::undetermined);
    // well above 0.01 and far below 0.9 mu0: weakening
    CHECK(classify_phase(input(0.02, 0.001, 0.3, 0.01), rule) == Phase::weakening);
    // r = 0.867, sigma_r = 0.0088: r + 2 sigma_r = 0.884 < 0.9
    CHECK(classify_phase(input(0.26, 0.002, 0.3, 0.002), rule) == Phase::weakening);
    // the same r with sigma_r = 0.0221: r + 2 sigma_r = 0.911 straddles 0.9
    CHECK(classify_phase(input(0.26, 0.005, 0.3, 0.005), rule) == Phase::undetermined);
    // r = 0.967, sigma_r = 0.0093: r - 2 sigma_r = 0.948 >= 0.9
    CHECK(classify_phase(input(0.29, 0.002, 0.3, 0.002), rule) == Phase::no_weakening);
    // r = 0.917 with tiny errors: significant fall, but less than 10 %: no weakening
    CHECK(classify_phase(input(0.275, 0.0001, 0.3, 0.0001), rule) == Phase::no_weakening);
    // no reference, not superlubric: undetermined
    CHECK(classify_phase(input(0.05, 0.001, nan, nan), rule) == Phase::undetermined);
    // unknown error: the interval is unknown
    CHECK(classify_phase(input(0.1, nan, 0.3, 0.01), rule) == Phase::undetermined);
    // no mu (a failed job): no phase
    CHECK(classify_phase(input(nan, nan, 0.3, 0.01), rule) == Phase::none);
    // the interval is what is given, not mu +- 2 err: an asymmetric one decides
    CHECK(classify_phase({0.008, 0.001, 0.0075, 0.0099, 0.3, 0.01}, rule) == Phase::superlubric);
    CHECK(classify_phase({0.008, 0.001, 0.0075, 0.0101, 0.3, 0.01}, rule) == Phase::undetermined);

    PhaseRule loose;
    loose.superlubric_mu = 0.02;
    loose.weakening_sigmas = 1.0;
    CHECK(classify_phase(input(0.015, 0.001, 0.3, 0.01), loose) == Phase::superlubric);
    CHECK(classify_phase(input(0.26, 0.005, 0.3, 0.005), loose) == Phase::weakening);  // 0.889 < 0.9

    CHECK(phase_name(Phase::none) == "none");
    CHECK(phase_name(Phase::no_weakening) == "no weakening");
    CHECK(phase_name(Phase::weakening) == "weakening");
    CHECK(phase_name(Phase::superlubric) == "superlubric");
    CHECK(phase_name(Phase::undetermined) == "undetermined");
}

TEST_CASE("friction ratio with first-order error") {
    // 0.15/0.3 = 0.5; error sqrt((0.01/0.3)^2 + (0.15 * 0.02 / 0.09)^2)
    //                 = sqrt(0.00111111 + 0.00111111) = 0.0471405
    const Ratio r = friction_ratio(0.15, 0.01, 0.3, 0.02);
    CHECK(r.value == near(0.5, 1e-9));
    CHECK(r.error == near(0.04714045208, 1e-6));
    const Ratio zero = friction_ratio(0.0, 0.01, 0.3, 0.02);  // error 0.01/0.3 only
    CHECK(zero.error == near(0.0333333333, 1e-6));
    CHECK(std::isnan(friction_ratio(0.15, 0.01, std::nan(""), 0.02).value));
}

TEST_CASE("fit of mu = c/u recovers c from exact and from noisy data") {
    const std::vector<double> u{1, 2, 4, 8};
    std::vector<double> mu, err(4, 0.001);
    for (double v : u) mu.push_back(0.1 / v);
    const InverseFit exact = fit_inverse_velocity(u, mu, err);
    CHECK(exact.points == 4);
    CHECK(exact.c == near(0.1, 1e-12));
    CHECK(exact.c_err < 1e-12);

    // A zero error takes the median of the positive ones (0.01, 0.03 -> 0.02):
    // x = 1/u = 1, 0.5, 0.25; w = 2500, 10000, 1111.1; mu = 0.12, 0.05, 0.025
    // sum w x mu = 300 + 250 + 6.944 = 556.944; sum w x^2 = 2500 + 2500 + 69.444 = 5069.444
    // c = 0.1098630; chi2 = 0.506849, c_err = sqrt(1/5069.444) sqrt(0.506849/2) = 0.00707040
    const InverseFit median = fit_inverse_velocity(std::vector<double>{1, 2, 4}, std::vector<double>{0.12, 0.05, 0.025},
                                                   std::vector<double>{0.0, 0.01, 0.03});
    CHECK(median.c == near(0.1098630, 1e-6));
    CHECK(median.chi2_per_dof == near(0.506849 / 2, 1e-5));
    CHECK(median.c_err == near(0.00707040, 1e-5));

    // Noisy: 20 points u = 1..20, sigma = 0.002. Unscaled error sigma / sqrt(sum 1/u^2)
    // = 0.002 / sqrt(1.59616) = 0.001583.
    Xoshiro256StarStar rng(17);
    std::vector<double> un, mun, en;
    for (int i = 1; i <= 20; ++i) {
        const double g = std::sqrt(-2 * std::log(1 - rng.uniform())) * std::cos(2 * pi * rng.uniform());
        un.push_back(i);
        mun.push_back(0.1 / i + 0.002 * g);
        en.push_back(0.002);
    }
    const InverseFit noisy = fit_inverse_velocity(un, mun, en);
    CHECK(noisy.points == 20);
    CHECK(std::abs(noisy.c - 0.1) < 3 * noisy.c_err);
    CHECK(noisy.c_err == near(0.001583 * std::sqrt(noisy.chi2_per_dof), 1e-3));
    CHECK(noisy.chi2_per_dof > 0.3);
    CHECK(noisy.chi2_per_dof < 2.5);

    const InverseFit empty = fit_inverse_velocity({}, {}, {});
    CHECK(empty.points == 0);
    CHECK(std::isnan(empty.c));
    CHECK_THROWS_AS(fit_inverse_velocity(u, mu, std::vector<double>{0.1}), std::invalid_argument);
    CHECK_THROWS_AS(fit_inverse_velocity(u, mu, std::vector<double>{0.1, -0.1, 0.1, 0.1}), std::invalid_argument);
}
