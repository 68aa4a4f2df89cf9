// The study's scene: what a user sets (SceneParams) and what follows from it (Scene).
//
// Units: particle diameter d, particle density rho_p and shearing speed V are 1.
// Pressure is in rho_p V^2, time in d/V, force in rho_p V^2 d^2.
#pragma once

#include <cmath>
#include <cstdint>
#include <optional>
#include <string_view>

namespace vibroshear {

// The normal contact law (engine/contact_law.hpp), chosen once per scene.
enum class ContactLaw : int {
    linear = 0,  // linear spring-dashpot (docs/model.md §2): k_n = stiffness p d
    hertz = 1,   // Hertzian spring-dashpot with velocity-independent restitution: k_h = stiffness^(3/2) p d^(1/2)
};
const char* contact_law_name(ContactLaw law);  // "linear", "hertz"

// How auto stiffness predicts a job's peak overlap (predicted_peak_overlap):
// impact, one grain between the vibrating plane and its return; calibrated, the
// three sources fitted to the study's lone-run grid; calibrated_flow, the same sources
// with the load's impacts fading past the flow regime, fitted to that grid and the
// adaptive run together (docs/model.md §10). The numbers are part of a job's identity.
enum class OverlapModel : int { impact = 0, calibrated = 1, calibrated_flow = 2 };
const char* overlap_model_name(OverlapModel model);  // "impact", "calibrated", "calibrated_flow"
// The overlap model named `name`, if it is one.
std::optional<OverlapModel> overlap_model_of(std::string_view name);
// The calibrated models (either), whose prediction auto stiffness keeps overlap_margin under max_overlap.
constexpr bool is_calibrated(OverlapModel m) { return m == OverlapModel::calibrated || m == OverlapModel::calibrated_flow; }

// What a user chooses for one simulation: the scene and its state point.
struct SceneParams {
    // --- scene (docs/model.md §1 and §2) ---
    int particles = 3150;          // N flowing spheres
    double restitution = 0.9;      // e_n, in (0, 1]
    ContactLaw contact_law = ContactLaw::linear;  // the normal law
    double friction = 0.0;         // microscopic sliding friction mu_p (0: frictionless, no history, torque or rotation)
    double tangential_stiffness = 2.0 / 7.0;  // k_t / k_n (with friction)
    double stiffness = 1e4;        // k_n / (p d); with auto_stiffness the least value (the study's 1e4). Hertz: the
                                   // same number d / delta_0, delta_0 the overlap under a force p d^2 (Scene::k_n)
    bool auto_stiffness = false;   // raise k_n just enough that the predicted peak overlap stays under max_overlap
    double max_overlap = 0.05;     // bound on the predicted peak overlap / d (auto_stiffness target, check warning)
    // With auto_stiffness: the prediction (a record of an older version, without it, was
    // of the impact model) and the factor it is multiplied by against max_overlap.
    OverlapModel overlap_model = OverlapModel::impact;
    double overlap_margin = 1.0;
    double dt_fraction = 0.02;     // dt / t_c
    double gravity = 0.0;          // g d / V^2, along -z (0: no gravity term at all)
    int wall_nx = 20;              // wall spheres per row (Lx = nx d)
    int wall_ny = 12;              // rows (Ly = ny sqrt(3)/2 d), even
    double dispersity = 0.0;       // width w of the flowing spheres' diameters, uniform in [1 - w/2, 1 + w/2] d
                                   // (0: all d; the planes' spheres are always d); in [0, 1]
    double initial_packing = 0.3;  // packing fraction of the random initial placement
    double skin = 0.2;             // Verlet skin / d, the least (System::choose_skin widens it for fast states)
    double shear_speed = 1.0;      // V of the shearing plane; 1 by the choice of units (0: layer at rest, for tests)
    // --- state point (docs/model.md §3) ---
    double pressure = 1.0;         // p / (rho_p V^2)
    double frequency = 0.0;        // f d / V   (0: plane at rest)
    double amplitude = 0.0;        // A / d
    std::uint64_t seed = 1;        // initial placement
};

// Everything derived from SceneParams, computed and validated once.
struct Scene {
    SceneParams params;
    int n_wall = 0;           // Nw = nx ny spheres per plane
    double Lx = 0, Ly = 0;    // periodic box
    double area = 0;          // Lx Ly
    double mass = 0;          // m = pi/6 (rho_p d^3)
    double plane_mass = 0;    // M = Nw m
    // Normal stiffness used (raised by auto_stiffness): linear, k_n = stiffness p d (force
    // per length); Hertz, k_h = stiffness^(3/2) p d^(1/2) (force per length^(3/2)), so that
    // under a force p d^2 both laws overlap by delta_0 = d / stiffness and the Hertz
    // contact's secant stiffness there, k_h delta_0^(1/2), is the linear k_n.
    double k_n = 0;
    double predicted_overlap = 0;  // predicted peak overlap / d at k_n by the calibrated model, whichever chose k_n
    double zeta = 0;          // damping ratio from e_n (linear law; with Hertz, of the tangential dashpot)
    double hertz_alpha = 0;   // Hertz: c_h = alpha sqrt(k_h m_eff) for restitution e_n (hertz_damping)
    double c_pp = 0;          // dashpot between flowing spheres (m_eff = m/2): c_n, or Hertz's c_h
    double c_pw = 0;          // dashpot between a flowing and a wall sphere (m_eff = m)
    double contact_time = 0;  // t_c of two flowing spheres, the smallest with dispersity (Hertz: at the relative impact speed V)
    double dt = 0;            // time step = t_c * dt_fraction
    // With friction (params.friction > 0; docs/model.md §2):
    double k_t = 0;           // tangential stiffness k_t = tangential_stiffness k_n (Hertz: of the secant k_h delta_0^(1/2))
    double ct_pp = 0, ct_pw = 0;  // tangential dashpots, c_n / 2 of each kind (LAMMPS's gamma_t = gamma_n / 2;
                                  // Hertz: of the linear c_n at that secant stiffness)
    double inertia = 0;       // moment of inertia of a sphere, m d^2 / 10
    double load = 0;          // p Lx Ly, the force pressing the shearing plane down
    double initial_height = 0;  // H at t = 0 (from N and initial_packing)
    double omega = 0;           // 2 pi f
    // A restart of the vibration (run.start "kicked"): from this time t_r on, the vibrating
    // plane oscillates from phase 0 about the height it had at t_r, as LAMMPS's fix move
    // redefined in mid-run moves it: its height is continuous, its velocity jumps from
    // 2 pi f A cos(omega t_r) to 2 pi f A, and its mean height moves by A sin(omega t_r).
    // 0: no restart (the motion A sin(omega t)).
    double vibration_restart = 0;
    // The vibrating plane's height and velocity at time t (docs/model.md §1).
    bool restarted(double t) const { return vibration_restart > 0.0 && t >= vibration_restart; }
    double vibration_z(double t) const {
        const double a = params.amplitude;
        if (restarted(t)) return a * std::sin(omega * vibration_restart) + a * std::sin(omega * (t - vibration_restart));
        return a * std::sin(omega * t);
    }
    double vibration_vz(double t) const {
        return params.amplitude * omega * std::cos(omega * (restarted(t) ? t - vibration_restart : t));
    }
    // Its mean velocity over [t - h, t + h]: (z(t + h) - z(t - h)) / (2 h).
    double vibration_mean_vz(double t, double h) const {
        const double a = params.amplitude, t0 = t - h, t1 = t + h;
        if (restarted(t0) == restarted(t1)) {
            const double shift = restarted(t0) ? vibration_restart : 0.0;
            return a * (std::sin(omega * (t1 - shift)) - std::sin(omega * (t0 - shift))) / (2.0 * h);
        }
        return (vibration_z(t1) - vibration_z(t0)) / (2.0 * h);
    }
    double cutoff = 0;          // largest contact distance + skin: max_diameter + skin
    // Size dispersity (params.dispersity > 0): the extreme diameters of the flowing spheres.
    double min_diameter = 1, max_diameter = 1;
    double max_overlap = 0;     // an overlap beyond this (/ d) is a numerical failure
};

// Validates params and derives the scene. Throws std::invalid_argument with a
// message naming the offending parameter and its value.
Scene make_scene(const SceneParams& params);

// The predicted peak overlap / d of a scene at normal stiffness k_n (Hertz: k_h).
//
// Impact model (overlap_model impact): the plane's peak speed v = 2 pi f A meets a grain
// that the plane launched at up to (1 + e) v and that comes back at that speed, an
// approach of (2 + e) v; the spring stops it (m_eff = m against the infinitely heavy plane,
// the dashpot neglected) within (2 + e) v sqrt(m/k_n) (Hertz: (5 m ((2 + e) v)^2 /
// (4 k_h))^(2/5)). Plus the static overlap of the load on one wall sphere's contact,
// F = p (sqrt 3 / 2) d^2: F / k_n (Hertz: (F / k_h)^(2/3)).
//
// Calibrated models (docs/model.md (10.2) and (10.2b)): the largest overlap a run
// reaches, as measured, is the quadrature sum of three sources, each the overlap of one
// contact: a force chain of the sheared layer carrying F = a p d^2; the vibrating plane's
// impacts at b u; and the impacts at the load's own speed, c sqrt(p / rho_p) g(Gamma)^(1/2),
// once the vibration lifts the layer (the shearing plane falling back on it):
//   delta^2 = (a p / k_n)^2 + (m / k_n) ((b u)^2 + c^2 p g(Gamma)).
// calibrated: g = min(Gamma, 1)^q, a = 173, b = 2.81, c = 5.15, q = 0.92 (fitted to the 436
// jobs of the study's lone-run grid at k_n = 1e4 p d or raised, linear law, e_n = 0.9).
// calibrated_flow: g = Gamma^q / (1 + (Gamma / Gamma_0)^s), the lift growing with Gamma
// and fading once the layer flows as a gas (OverlapCalibrationFlow; fitted to that grid
// and the adaptive run's jobs at raised k_n together). Hertz: each source's overlap by
// Hertz's law (F: (F / k_h)^(2/3); speed v: (5 m v^2 / (4 k_h))^(2/5)), the same constants
// (not calibrated for Hertz).
double predicted_peak_overlap(const SceneParams& params, double k_n);

// The calibrated models' constants (predicted_peak_overlap).
struct OverlapCalibration {
    static constexpr double chain = 173.0, plane = 2.81, load = 5.15, lift = 0.92;
};
struct OverlapCalibrationFlow {
    static constexpr double chain = 168.0, plane = 3.04, load = 9.48, lift = 1.54, gamma_0 = 1.74, fade = 5.63;
};

// The least stiffness at or above the configured one (k_n >= stiffness p d, Hertz
// k_h >= stiffness^(3/2) p d^(1/2)) whose predicted peak overlap times overlap_margin
// (calibrated model; 1 for the impact model) is at most max_overlap.
double stiffness_for_overlap(const SceneParams& params);
// The configured normal stiffness of the scene's law: stiffness p d, or Hertz's
// stiffness^(3/2) p d^(1/2).
double configured_stiffness(const SceneParams& params);
// The k_n a scene uses as scene.stiffness counts it: k_n/(p d), or Hertz's
// (k_h/(p d^(1/2)))^(2/3) (the configured stiffness, or what auto raised it to).
double stiffness_setting(const Scene& scene);

// zeta = -ln(e) / sqrt(pi^2 + ln(e)^2)
double damping_ratio(double restitution);
// t_c = pi / sqrt(k/m_eff - (c/(2 m_eff))^2)
double contact_time(double k, double c, double m_eff);

// The dimensionless Hertz collision x'' = -x^(3/2) - alpha x^(1/4) x', x(0) = 0,
// x'(0) = 1 (engine/contact_law.hpp), integrated until x returns to zero (RK4 at step h
// of a smooth reformulation, scene.cpp: converges as h^4, 1e-13 at h = 1e-3): its
// restitution -x'(end) and duration tau_c.
struct HertzCollision {
    double restitution, duration;
};
HertzCollision hertz_collision(double alpha, double h = 1e-3);
// The alpha whose collision has restitution e (in (0, 1]; 0 for e = 1), to 1e-12 in e
// (regula falsi, Illinois, on a bracket of alpha).
double hertz_damping(double restitution);
// Hertz contact time of an impact at relative normal speed v:
// tau_c(alpha) (m_eff/k_h)^(2/5) v^(-1/5).
double hertz_contact_time(double k_h, double alpha, double m_eff, double v);

}  // namespace vibroshear
