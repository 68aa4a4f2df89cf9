// Derived physics per job, in the reduced units of the scene (d = rho_p = V = 1):
// p stands for p/(rho_p V^2), f for f d/V, A for A/d.
#include "sweep/stats/analysis.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

namespace vibroshear {

namespace {

constexpr double nan = std::numeric_limits<double>::quiet_NaN();
constexpr double two_pi = 2.0 * std::numbers::pi;

void require_positive_pressure(double p, const char* where) {
    if (!(p > 0) || !std::isfinite(p)) {
        std::ostringstream msg;
        msg << where << ": pressure p = " << p << " (must be finite and > 0)";
        throw std::invalid_argument(msg.str());
    }
}

}  // namespace

// u = 2 pi f A / V, the peak speed of the vibrating plane.
double velocity_amplitude(double f, double A) { return two_pi * f * A; }

// Gamma = rho_p d A (2 pi f)^2 / p: the plane's peak acceleration against the
// acceleration the pressure gives one grain layer.
double vibration_intensity(double p, double f, double A) {
    require_positive_pressure(p, "vibration_intensity");
    const double omega = two_pi * f;
    return A * omega * omega / p;
}

// Eq. 1 of the study: the total energy spent per unit shear work, relative to the
// unvibrated layer, minus one:
//   eps = mu/mu0 + (1/mu0) (1/(24 eta sqrt 3)) (2 pi f)^3 (1/p) A^2
//         + (2/(mu0 pi)) (2 pi f) A - 1.
// Without a usable reference (mu0 NaN or <= 0) the penalty is undefined: NaN.
double energy_penalty(double mu, double mu0, double p, double f, double A, double efficiency) {
    require_positive_pressure(p, "energy_penalty");
    if (!(efficiency > 0)) {
        std::ostringstream msg;
        msg << "energy_penalty: efficiency eta = " << efficiency << " (must be > 0)";
        throw std::invalid_argument(msg.str());
    }
    if (!(mu0 > 0)) return nan;
    const double omega = two_pi * f;
    const double inertial = omega * omega * omega * A * A / (p * 24.0 * efficiency * std::numbers::sqrt3);
    const double vibration = 2.0 / std::numbers::pi * omega * A;
    return mu / mu0 + inertial / mu0 + vibration / mu0 - 1.0;
}

// The study's estimate of the power the vibrating plane spends: the pressure force
// p Lx Ly times the mean plane speed (2/pi) 2 pi f A.
double vibration_power_estimate(double p, double f, double A, double area) {
    return p * (2.0 / std::numbers::pi) * two_pi * f * A * area;
}

// Since Gamma = u^2 / (A p), a boundary Gamma = G0 is the speed u = sqrt(G0 A p).
double weakening_onset_u(double p, double A) { return std::sqrt(0.1 * A * p); }
double independent_regime_u(double p, double A) { return std::sqrt(0.2 * A * p); }

std::string_view phase_name(Phase phase) {
    switch (phase) {
        case Phase::none: return "none";
        case Phase::no_weakening: return "no weakening";
        case Phase::weakening: return "weakening";
        case Phase::superlubric: return "superlubric";
        case Phase::undetermined: return "undetermined";
    }
    throw std::invalid_argument("phase_name: unknown phase " + std::to_string(static_cast<int>(phase)));
}

// The interval decides, not the mean: a point is superlubric only when all of mu's
// interval lies below superlubric_mu, weakening only when mu/mu0 lies below
// weakening_ratio by more than weakening_sigmas of its error (which also makes the
// fall mu0 - mu significant), no weakening only when it lies above by as much.
// Anything in between straddles a boundary and is undetermined, as is a point whose
// reference failed (mu0 unknown) unless it is superlubric regardless of mu0.
Phase classify_phase(const PhaseInput& in, const PhaseRule& rule) {
    if (!std::isfinite(in.mu)) return Phase::none;
    if (in.ci_high < rule.superlubric_mu) return Phase::superlubric;
    if (!(in.ci_low >= rule.superlubric_mu)) return Phase::undetermined;  // straddles, or a NaN interval
    const Ratio r = friction_ratio(in.mu, in.mu_err, in.mu0, in.mu0_err);
    if (!(in.mu0 > 0) || !std::isfinite(r.value) || !std::isfinite(r.error)) return Phase::undetermined;
    const double margin = rule.weakening_sigmas * r.error;
    if (r.value + margin < rule.weakening_ratio) return Phase::weakening;
    if (r.value - margin >= rule.weakening_ratio) return Phase::no_weakening;
    return Phase::undetermined;
}

// Eqs. 2 and 3: no weakening below Gamma = 0.1; superlubric where u exceeds both 10
// (mu = 0.1/u < 0.01) and the onset of the pressure-independent regime; weakening between.
Phase predicted_phase(double p, double f, double A) {
    const double gamma = vibration_intensity(p, f, A);
    if (gamma < 0.1) return Phase::no_weakening;
    const double u = velocity_amplitude(f, A);
    if (u > std::max(10.0, independent_regime_u(p, A))) return Phase::superlubric;
    return Phase::weakening;
}

// r = mu/mu0, sigma_r^2 = (sigma_mu/mu0)^2 + (mu sigma_mu0/mu0^2)^2 (independent errors,
// first order). This form stays finite for mu = 0. mu0 NaN or 0: NaN.
Ratio friction_ratio(double mu, double mu_err, double mu0, double mu0_err) {
    if (!(mu0 != 0) || !std::isfinite(mu0)) return {nan, nan};
    const double a = mu_err / mu0;
    const double b = mu * mu0_err / (mu0 * mu0);
    return {mu / mu0, std::sqrt(a * a + b * b)};
}

// Weighted least squares of mu = c x with x = 1/u: minimising
// chi2 = sum w (mu - c x)^2, w = 1/sigma^2, gives c = sum w x mu / sum w x^2 with
// variance 1 / sum w x^2; that error is scaled by sqrt(chi2/dof), dof = points - 1,
// when dof > 0 (so it reflects the actual scatter). Points with a non-finite u, mu or
// error, or with u <= 0, are skipped (not counted). A zero error would give an
// infinite weight: such points take the median of the positive errors, or, if no
// error is positive, every point has unit weight.
InverseFit fit_inverse_velocity(std::span<const double> u, std::span<const double> mu,
                                std::span<const double> mu_err) {
    if (u.size() != mu.size() || u.size() != mu_err.size())
        throw std::invalid_argument("fit_inverse_velocity: " + std::to_string(u.size()) + " velocities, " +
                                    std::to_string(mu.size()) + " frictions, " +
                                    std::to_string(mu_err.size()) + " errors (must be equal)");
    std::vector<double> xs, ys, es;
    for (std::size_t i = 0; i < u.size(); ++i) {
        if (!(std::isfinite(u[i]) && std::isfinite(mu[i]) && std::isfinite(mu_err[i]) && u[i] > 0)) continue;
        if (mu_err[i] < 0) {
            std::ostringstream msg;
            msg << "fit_inverse_velocity: point " << i << " has error " << mu_err[i] << " (must be >= 0)";
            throw std::invalid_argument(msg.str());
        }
        xs.push_back(1.0 / u[i]);
        ys.push_back(mu[i]);
        es.push_back(mu_err[i]);
    }
    InverseFit fit;
    fit.points = static_cast<int>(xs.size());
    if (xs.empty()) {
        fit.c = fit.c_err = fit.chi2_per_dof = nan;
        return fit;
    }
    std::vector<double> positive;
    for (double e : es)
        if (e > 0) positive.push_back(e);
    double substitute = 1.0;
    if (!positive.empty()) {
        std::sort(positive.begin(), positive.end());
        const std::size_t h = positive.size() / 2;
        substitute = positive.size() % 2 ? positive[h] : 0.5 * (positive[h - 1] + positive[h]);
    }
    std::vector<double> w(xs.size());
    for (std::size_t i = 0; i < xs.size(); ++i) {
        const double e = (es[i] > 0 && !positive.empty()) ? es[i] : substitute;
        w[i] = 1.0 / (e * e);
    }
    double sxx = 0, sxy = 0;
    for (std::size_t i = 0; i < xs.size(); ++i) {
        sxx += w[i] * xs[i] * xs[i];
        sxy += w[i] * xs[i] * ys[i];
    }
    fit.c = sxy / sxx;
    double chi2 = 0;
    for (std::size_t i = 0; i < xs.size(); ++i) {
        const double r = ys[i] - fit.c * xs[i];
        chi2 += w[i] * r * r;
    }
    const double raw_error = std::sqrt(1.0 / sxx);
    const int dof = fit.points - 1;
    if (dof > 0) {
        fit.chi2_per_dof = chi2 / dof;
        fit.c_err = raw_error * std::sqrt(fit.chi2_per_dof);
    } else {
        fit.chi2_per_dof = nan;
        fit.c_err = raw_error;
    }
    return fit;
}

}  // namespace vibroshear
