#include "engine/scene.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <sstream>
#include <stdexcept>
#include <string>

namespace vibroshear {

namespace {

[[noreturn]] void refuse(const std::string& name, double value, const std::string& why) {
    std::ostringstream os;
    os.precision(10);
    os << name << " = " << value << ": " << why;
    throw std::invalid_argument(os.str());
}

void require_finite(const char* name, double value) {
    if (!std::isfinite(value)) refuse(name, value, "must be a finite number");
}

// The tallest initial layer we accept: beyond it the "dilute" start is a gas that
// takes longer to compress than any sensible transient.
constexpr double max_initial_height = 1000.0;

}  // namespace

const char* contact_law_name(ContactLaw law) {
    switch (law) {
        case ContactLaw::linear: return "linear";
        case ContactLaw::hertz: return "hertz";
    }
    return "unknown";
}

HertzCollision hertz_collision(double alpha, double h) {
    // In time the force's x^(1/4) is not smooth where the contact begins and ends (a
    // fixed-step integrator converges there only as h^(3/2)). With x = y^4 and the clock
    // dt = 4 y^3 ds the collision is a polynomial system, smooth throughout:
    //   dy/ds = v,  dv/ds = -4 y^9 - 4 alpha y^4 v,  dt/ds = 4 y^3   (v = dx/dt),
    // from y = 0, v = 1, t = 0 until y is back at 0; RK4 in s converges as h^4.
    constexpr double longest = 1e3;
    struct D {
        double y, v, t;
    };
    const auto rate = [alpha](const D& d) {
        const double y3 = d.y * d.y * d.y, y4 = y3 * d.y;
        return D{d.v, -4.0 * y4 * (y4 * d.y + alpha * d.v), 4.0 * y3};
    };
    const auto at = [](const D& d, const D& r, double f) { return D{d.y + f * r.y, d.v + f * r.v, d.t + f * r.t}; };
    D d{0.0, 1.0, 0.0};
    for (double s = 0.0; s < longest; s += h) {
        const D k1 = rate(d), k2 = rate(at(d, k1, 0.5 * h)), k3 = rate(at(d, k2, 0.5 * h)), k4 = rate(at(d, k3, h));
        const D next{d.y + h / 6.0 * (k1.y + 2.0 * k2.y + 2.0 * k3.y + k4.y),
                     d.v + h / 6.0 * (k1.v + 2.0 * k2.v + 2.0 * k3.v + k4.v),
                     d.t + h / 6.0 * (k1.t + 2.0 * k2.t + 2.0 * k3.t + k4.t)};
        if (next.y <= 0.0 && s > 0.0) {
            // Back at y = 0 within this step, where v and t hardly change (their rates vanish
            // as y^3): linear interpolation.
            const double f = d.y / (d.y - next.y);
            return {-(d.v + f * (next.v - d.v)), d.t + f * (next.t - d.t)};
        }
        d = next;
    }
    return {0.0, d.t};  // no rebound within the longest collision considered
}

double hertz_damping(double restitution) {
    if (restitution >= 1.0) return 0.0;
    // e(alpha) falls from 1 at alpha = 0 to 0; bracket the root, then regula falsi with
    // the Illinois halving, which keeps the bracket and converges superlinearly.
    double lo = 0.0, e_lo = 1.0 - restitution;
    double hi = 1.0, e_hi = hertz_collision(hi).restitution - restitution;
    while (e_hi > 0.0) {
        lo = hi;
        e_lo = e_hi;
        hi *= 2.0;
        e_hi = hertz_collision(hi).restitution - restitution;
    }
    int side = 0;
    for (int iter = 0; iter < 200 && hi - lo > 1e-14 * hi; ++iter) {
        const double mid = (lo * e_hi - hi * e_lo) / (e_hi - e_lo);
        const double e_mid = hertz_collision(mid).restitution - restitution;
        if ((e_mid > 0.0) == (e_lo > 0.0)) {
            lo = mid;
            e_lo = e_mid;
            if (side == -1) e_hi *= 0.5;
            side = -1;
        } else {
            hi = mid;
            e_hi = e_mid;
            if (side == 1) e_lo *= 0.5;
            side = 1;
        }
    }
    return 0.5 * (lo + hi);
}

double hertz_contact_time(double k_h, double alpha, double m_eff, double v) {
    return hertz_collision(alpha).duration * std::pow(m_eff / k_h, 0.4) * std::pow(v, -0.2);
}

double configured_stiffness(const SceneParams& p) {
    return p.contact_law == ContactLaw::hertz ? std::pow(p.stiffness, 1.5) * p.pressure : p.stiffness * p.pressure;
}

double stiffness_setting(const Scene& s) {
    const double k = s.k_n / s.params.pressure;
    return s.params.contact_law == ContactLaw::hertz ? std::cbrt(k * k) : k;
}

double damping_ratio(double restitution) {
    const double l = std::log(restitution);
    return -l / std::sqrt(std::numbers::pi * std::numbers::pi + l * l);
}

// The heaviest flowing sphere's mass (the one that overlaps most in a given impact).
static double heaviest_mass(const SceneParams& p) { return std::numbers::pi / 6.0 * std::pow(1.0 + 0.5 * p.dispersity, 3); }

const char* overlap_model_name(OverlapModel model) {
    switch (model) {
    case OverlapModel::calibrated: return "calibrated";
    case OverlapModel::calibrated_flow: return "calibrated_flow";
    case OverlapModel::impact: break;
    }
    return "impact";
}

std::optional<OverlapModel> overlap_model_of(std::string_view name) {
    for (OverlapModel m : {OverlapModel::impact, OverlapModel::calibrated, OverlapModel::calibrated_flow})
        if (name == overlap_model_name(m)) return m;
    return std::nullopt;
}

namespace {

// A calibrated model's three sources (predicted_peak_overlap): the force chains' force,
// and the squares of the two impact speeds.
struct OverlapSources {
    double chain_force = 0, plane_speed_sq = 0, load_speed_sq = 0;
};
OverlapSources overlap_sources(const SceneParams& p) {
    const double w = 2.0 * std::numbers::pi * p.frequency;
    const double u = w * p.amplitude;
    const double gamma = p.amplitude * w * w / p.pressure;
    if (p.overlap_model == OverlapModel::calibrated_flow) {
        using C = OverlapCalibrationFlow;
        const double lift = std::pow(gamma, C::lift) / (1.0 + std::pow(gamma / C::gamma_0, C::fade));
        return {C::chain * p.pressure, C::plane * C::plane * u * u, C::load * C::load * p.pressure * lift};
    }
    using C = OverlapCalibration;
    return {C::chain * p.pressure, C::plane * C::plane * u * u,
            C::load * C::load * p.pressure * std::pow(std::min(gamma, 1.0), C::lift)};
}

}  // namespace

double predicted_peak_overlap(const SceneParams& p, double k_n) {
    if (is_calibrated(p.overlap_model)) {
        const double m = heaviest_mass(p);
        const OverlapSources s = overlap_sources(p);
        if (p.contact_law == ContactLaw::hertz) {
            const double chain = std::pow(s.chain_force / k_n, 2.0 / 3.0);
            const double plane = std::pow(1.25 * m * s.plane_speed_sq / k_n, 0.4);
            const double load = std::pow(1.25 * m * s.load_speed_sq / k_n, 0.4);
            return std::sqrt(chain * chain + plane * plane + load * load);
        }
        const double chain = s.chain_force / k_n;
        return std::sqrt(chain * chain + m / k_n * (s.plane_speed_sq + s.load_speed_sq));
    }
    const double m = heaviest_mass(p);
    const double v = 2.0 * std::numbers::pi * p.frequency * p.amplitude;
    const double approach = (2.0 + p.restitution) * v;
    const double load_per_wall_sphere = p.pressure * std::sqrt(3.0) / 2.0;
    if (p.contact_law == ContactLaw::hertz)
        return std::pow(1.25 * m * approach * approach / k_n, 0.4) + std::pow(load_per_wall_sphere / k_n, 2.0 / 3.0);
    return approach * std::sqrt(m / k_n) + load_per_wall_sphere / k_n;
}

// With x = 1/sqrt(k): F x^2 + a sqrt(m) x = bound, the positive root x gives k = 1/x^2.
// Hertz: the predicted overlap falls with k_h; bisection on log k_h.
double stiffness_for_overlap(const SceneParams& p) {
    const double floor = configured_stiffness(p);
    const bool calibrated = is_calibrated(p.overlap_model);
    const double bound = calibrated ? p.max_overlap / p.overlap_margin : p.max_overlap;
    if (predicted_peak_overlap(p, floor) <= bound) return floor;
    if (p.contact_law == ContactLaw::hertz) {
        double lo = floor, hi = 2.0 * floor;
        while (predicted_peak_overlap(p, hi) > bound) lo = hi, hi *= 2.0;
        for (int iter = 0; iter < 200 && hi - lo > 1e-13 * hi; ++iter) {
            const double mid = std::sqrt(lo * hi);
            (predicted_peak_overlap(p, mid) > bound ? lo : hi) = mid;
        }
        return hi;
    }
    if (calibrated) {
        // With x = 1/k: A^2 x^2 + B x = bound^2, A the chain force, B = m (the speeds'
        // squares); the positive root in the form that does not cancel.
        const OverlapSources s = overlap_sources(p);
        const double A = s.chain_force, B = heaviest_mass(p) * (s.plane_speed_sq + s.load_speed_sq);
        const double x = 2.0 * bound * bound / (B + std::sqrt(B * B + 4.0 * A * A * bound * bound));
        return std::max(floor, 1.0 / x);
    }
    const double m = heaviest_mass(p);
    const double b = (2.0 + p.restitution) * 2.0 * std::numbers::pi * p.frequency * p.amplitude * std::sqrt(m);
    const double F = p.pressure * std::sqrt(3.0) / 2.0;
    const double x = 2.0 * p.max_overlap / (b + std::sqrt(b * b + 4.0 * F * p.max_overlap));
    return std::max(floor, 1.0 / (x * x));
}

double contact_time(double k, double c, double m_eff) {
    const double g = c / (2.0 * m_eff);
    return std::numbers::pi / std::sqrt(k / m_eff - g * g);
}

Scene make_scene(const SceneParams& p) {
    for (auto [name, v] : {std::pair{"restitution", p.restitution}, {"friction", p.friction}, {"max_overlap", p.max_overlap},
                           {"stiffness", p.stiffness}, {"dt_fraction", p.dt_fraction},
                           {"gravity", p.gravity}, {"initial_packing", p.initial_packing},
                           {"skin", p.skin}, {"pressure", p.pressure}, {"frequency", p.frequency},
                           {"amplitude", p.amplitude}, {"shear_speed", p.shear_speed}})
        require_finite(name, v);
    if (p.particles < 1) refuse("particles", p.particles, "needs at least one flowing sphere");
    if (!(p.restitution > 0.0 && p.restitution <= 1.0)) refuse("restitution", p.restitution, "is outside (0, 1]");
    if (p.friction < 0.0) refuse("friction", p.friction, "must be >= 0");
    require_finite("tangential_stiffness", p.tangential_stiffness);
    if (!(p.tangential_stiffness > 0.0 && p.tangential_stiffness <= 1.0))
        refuse("tangential_stiffness", p.tangential_stiffness, "k_t/k_n is outside (0, 1]");
    if (!(p.stiffness > 0.0)) refuse("stiffness", p.stiffness, "k_n/(p d) must be > 0");
    if (!(p.dt_fraction > 0.0 && p.dt_fraction <= 0.1))
        refuse("dt_fraction", p.dt_fraction, "dt/t_c is outside (0, 0.1]");
    if (p.gravity < 0.0) refuse("gravity", p.gravity, "must be >= 0 (it acts along -z)");
    if (!(p.skin > 0.0 && p.skin <= 1.0)) refuse("skin", p.skin, "is outside (0, 1] d");
    if (!(p.pressure > 0.0)) refuse("pressure", p.pressure, "p/(rho V^2) must be > 0");
    if (p.frequency < 0.0) refuse("frequency", p.frequency, "f d/V must be >= 0");
    if (p.amplitude < 0.0) refuse("amplitude", p.amplitude, "A/d must be >= 0");
    if (p.shear_speed < 0.0) refuse("shear_speed", p.shear_speed, "must be >= 0");
    if (!(p.initial_packing > 0.0 && p.initial_packing <= 0.4))
        refuse("initial_packing", p.initial_packing, "is outside (0, 0.4]: random placement jams near 0.38");

    require_finite("dispersity", p.dispersity);
    if (!(p.dispersity >= 0.0 && p.dispersity <= 1.0))
        refuse("dispersity", p.dispersity, "the width of the diameters' distribution is outside [0, 1] d");
    Scene s;
    s.params = p;
    s.min_diameter = 1.0 - 0.5 * p.dispersity;
    s.max_diameter = 1.0 + 0.5 * p.dispersity;
    s.cutoff = s.max_diameter + p.skin;
    if (p.wall_ny < 2 || p.wall_ny % 2 != 0)
        refuse("wall_cells[1]", p.wall_ny, "the number of rows must be even and >= 2 for a periodic hexagonal plane");
    s.Lx = p.wall_nx;
    s.Ly = p.wall_ny * std::sqrt(3.0) / 2.0;
    // The cell list needs three cells of at least d + skin across each periodic side.
    if (s.Lx < 3.0 * s.cutoff)
        refuse("wall_cells[0]", p.wall_nx, "the box must be at least 3 (d + skin) long in x: use >= " +
                                               std::to_string(static_cast<int>(std::ceil(3.0 * s.cutoff))));
    if (s.Ly < 3.0 * s.cutoff)
        refuse("wall_cells[1]", p.wall_ny,
               "the box must be at least 3 (d + skin) wide in y: use >= " +
                   std::to_string(2 * static_cast<int>(std::ceil(3.0 * s.cutoff / std::sqrt(3.0)))));
    s.n_wall = p.wall_nx * p.wall_ny;
    s.area = s.Lx * s.Ly;
    s.mass = std::numbers::pi / 6.0;
    s.plane_mass = s.n_wall * s.mass;
    if (!(p.max_overlap > 0.0 && p.max_overlap < 0.3))
        refuse("max_overlap", p.max_overlap, "the bound on the predicted overlap is outside (0, 0.3) d");
    if (!(p.overlap_margin >= 1.0 && p.overlap_margin <= 10.0))
        refuse("overlap_margin", p.overlap_margin, "the margin of the predicted overlap under max_overlap is outside [1, 10]");
    if (p.contact_law != ContactLaw::linear && p.contact_law != ContactLaw::hertz)
        refuse("contact_law", static_cast<int>(p.contact_law), "is neither linear (0) nor hertz (1)");
    const bool hertz = p.contact_law == ContactLaw::hertz;
    s.k_n = p.auto_stiffness ? stiffness_for_overlap(p) : configured_stiffness(p);
    // The prediction of the calibrated model that chose k_n, or for any other job (a fixed
    // stiffness, the impact rule) the best estimate of the peak, calibrated_flow's.
    SceneParams calibrated = p;
    if (!is_calibrated(p.overlap_model)) calibrated.overlap_model = OverlapModel::calibrated_flow;
    s.predicted_overlap = predicted_peak_overlap(calibrated, s.k_n);
    s.zeta = damping_ratio(p.restitution);
    // The stiffness of a linear spring as stiff as this contact: k_n, or Hertz's secant
    // stiffness at the overlap delta_0 under a force p d^2, k_h delta_0^(1/2) =
    // k_h^(2/3) p^(1/3) (= stiffness p d without auto stiffness).
    const double k_linear = hertz ? std::cbrt(s.k_n * s.k_n * p.pressure) : s.k_n;
    const double c_linear_pp = 2.0 * s.zeta * std::sqrt(k_linear * s.mass / 2.0);
    const double c_linear_pw = 2.0 * s.zeta * std::sqrt(k_linear * s.mass);
    // The contact time, and so dt, of the shortest contact: two of the smallest spheres
    // (m_eff = m/2 without dispersity).
    const double lightest_pair = s.mass * std::pow(s.min_diameter, 3) / 2.0;
    if (hertz) {
        // dt from the contact time of two flowing spheres meeting at the relative normal
        // speed V (= 1): an impact at speed v lasts (V/v)^(1/5) as long, so a plane at
        // 126 V gives contacts 0.38 as long (19 steps at dt = t_c/50).
        s.hertz_alpha = hertz_damping(p.restitution);
        s.c_pp = s.hertz_alpha * std::sqrt(s.k_n * s.mass / 2.0);
        s.c_pw = s.hertz_alpha * std::sqrt(s.k_n * s.mass);
        s.contact_time = hertz_contact_time(s.k_n, s.hertz_alpha, lightest_pair, 1.0);
    } else {
        s.c_pp = c_linear_pp;
        s.c_pw = c_linear_pw;
        s.contact_time = p.dispersity > 0.0
                             ? contact_time(s.k_n, 2.0 * s.zeta * std::sqrt(s.k_n * lightest_pair), lightest_pair)
                             : contact_time(s.k_n, s.c_pp, s.mass / 2.0);
    }
    s.dt = s.contact_time * p.dt_fraction;
    if (p.friction > 0.0) {
        s.k_t = p.tangential_stiffness * k_linear;
        s.ct_pp = 0.5 * c_linear_pp;
        s.ct_pw = 0.5 * c_linear_pw;
        s.inertia = s.mass / 10.0;
    }
    s.load = p.pressure * s.area;
    s.omega = 2.0 * std::numbers::pi * p.frequency;
    s.max_overlap = 0.3;
    if (p.frequency > 0.0 && 1.0 / p.frequency < 20.0 * s.dt)
        refuse("frequency", p.frequency,
               "the vibration period 1/f = " + std::to_string(1.0 / p.frequency) + " is shorter than 20 time steps (dt = " +
                   std::to_string(s.dt) + ")");

    // Initial layer: centres between 1 d above the lower plane and 1 d below the upper one,
    // at the requested packing fraction of the slab between the planes.
    // (With dispersity the mean volume: <d^3> = 1 + w^2/4 for diameters uniform in 1 +- w/2.)
    const double sphere_volume = p.particles * s.mass * (p.dispersity > 0.0 ? 1.0 + 0.25 * p.dispersity * p.dispersity : 1.0);
    s.initial_height = 1.0 + sphere_volume / (s.area * p.initial_packing);
    if (s.initial_height > max_initial_height) {
        std::ostringstream os;
        os << "particles = " << p.particles << ": at initial_packing " << p.initial_packing << " in a "
           << p.wall_nx << " x " << p.wall_ny << " box they need an initial height of " << s.initial_height
           << " d (limit " << max_initial_height << " d): use fewer particles or larger wall_cells";
        throw std::invalid_argument(os.str());
    }
    s.initial_height = std::max(s.initial_height, 2.0 + s.cutoff);
    return s;
}

}  // namespace vibroshear
