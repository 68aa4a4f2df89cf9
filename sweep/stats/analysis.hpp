// Derived physics per job (docs/model.md §3): velocity amplitude, Gamma, the energy
// penalty of eq. 1, the predicted boundaries of eqs. 2 and 3, and the phase.
#pragma once

#include <span>
#include <string_view>

#include "sweep/config/config.hpp"

namespace vibroshear {

// u = 2 pi f A / V
double velocity_amplitude(double f, double A);
// Gamma = rho_p d A (2 pi f)^2 / p
double vibration_intensity(double p, double f, double A);

// eps = mu/mu0 + (1/mu0) (1/(24 eta sqrt 3)) (2 pi f)^3 (1/p) A^2 + (2/(mu0 pi)) (2 pi f) A - 1
double energy_penalty(double mu, double mu0, double p, double f, double A, double efficiency);

// The study's estimate of the vibration power: p (2/pi) 2 pi f A Lx Ly.
double vibration_power_estimate(double p, double f, double A, double area);

// Eq. 2: weakening starts at Gamma = 0.1, u = sqrt(0.1 A p).
double weakening_onset_u(double p, double A);
// Eq. 3: pressure-independent regime above Gamma = 0.2, u = sqrt(0.2 A p), where mu = 0.1/u.
double independent_regime_u(double p, double A);

// none: no phase (no finished run); undetermined: mu's interval straddles a boundary.
enum class Phase : int { none = -1, no_weakening = 0, weakening = 1, superlubric = 2, undetermined = 3 };
// "none", "no weakening", "weakening", "superlubric", "undetermined"
std::string_view phase_name(Phase phase);

// What a measured phase is decided from: mu with its standard error and its interval
// (at the config's confidence), mu0 with its standard error.
struct PhaseInput {
    double mu = 0, mu_err = 0, ci_low = 0, ci_high = 0;
    double mu0 = 0, mu0_err = 0;
};

// The measured phase, from the interval rather than the mean (rule in PhaseRule, s its
// superlubric_mu, k its weakening_sigmas, r = mu/mu0 with error sigma_r):
// mu NaN: none. ci_high < s: superlubric. ci_low < s <= ci_high: undetermined.
// No usable mu0: undetermined. r + k sigma_r < weakening_ratio: weakening.
// r - k sigma_r >= weakening_ratio: no weakening. Otherwise undetermined.
Phase classify_phase(const PhaseInput& in, const PhaseRule& rule);

// The phase eqs. 2 and 3 predict: no weakening for Gamma < 0.1, superlubric for
// u > max(10, eq. 3), weakening otherwise.
Phase predicted_phase(double p, double f, double A);

// mu/mu0 with first-order propagated standard error.
struct Ratio {
    double value = 0;
    double error = 0;
};
Ratio friction_ratio(double mu, double mu_err, double mu0, double mu0_err);

// Weighted least-squares fit of mu = c / u over the points given (the caller selects
// Gamma > fit_gamma_min). Weights 1/mu_err^2 (points with zero error get the median
// error). c_err is the fit's standard error scaled by sqrt(chi2/dof) when dof > 0.
struct InverseFit {
    double c = 0;
    double c_err = 0;
    double chi2_per_dof = 0;
    int points = 0;
};
InverseFit fit_inverse_velocity(std::span<const double> u, std::span<const double> mu,
                                std::span<const double> mu_err);

}  // namespace vibroshear
