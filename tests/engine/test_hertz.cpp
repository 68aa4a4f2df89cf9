// The Hertzian spring-dashpot (engine/contact_law.hpp, HertzSpringDashpot): isolated
// collisions against the analytic contact time of an undamped Hertz contact and against
// the restitution asked for, at several impact speeds (it must not depend on them),
// between two flowing spheres (m_eff = m/2) and against a wall sphere (m_eff = m); its
// energy account; friction on it; and a sheared layer's energy balance.
#include <doctest/doctest.h>

#include <cmath>
#include <numbers>

#include "engine/pair_loop.hpp"
#include "sphere_on_plane.hpp"
#include "helpers.hpp"

using namespace vibroshear;
using namespace vibroshear::testing;

namespace {

Scene hertz_scene(double restitution, double dt_fraction, double stiffness = 1e4) {
    SceneParams p;
    p.contact_law = ContactLaw::hertz;
    p.restitution = restitution;
    p.dt_fraction = dt_fraction;
    p.stiffness = stiffness;
    p.particles = 2;
    return make_scene(p);
}

// The undamped Hertz collision's dimensionless duration, from energy conservation:
// x_max = (5/4)^(2/5), tau_c = 2 x_max int_0^1 du / sqrt(1 - u^(5/2))
//       = 2 (5/4)^(2/5) Gamma(7/5) sqrt(pi) / Gamma(9/10).
const double tau_undamped = 2.0 * std::pow(1.25, 0.4) * std::tgamma(1.4) * std::sqrt(std::numbers::pi) / std::tgamma(0.9);

struct Collision {
    double restitution;  // |relative normal speed after| / |before|
    double duration;     // time with overlap > 0
    double lost;         // kinetic energy lost
    double dissipated;   // by the dashpots, as the energy account counts it
};

// Two spheres head on at relative speed v along x (far from both planes), or one falling
// at speed v straight onto wall sphere (0, 0) of the resting plane; the contact starts a
// fraction `phase` of a step later than a whole number of steps.
Collision collide(const Scene& s, bool wall, double v, double phase) {
    const WallLattice lat(s.params.wall_nx, s.params.wall_ny);
    const WallSite w = lat.site(0, 0, 0.0);
    const double gap = 20.0 * v * s.dt + phase * v * s.dt;  // about 20 steps before the contact
    const ParticleState start =
        wall ? particles({{{w.x, w.y, 1.0 + gap, 0, 0, -v}}})
             : particles({{{5.0, 3.0, 10.0, 0.5 * v, 0, 0}}, {{6.0 + gap, 3.0, 10.0, -0.5 * v, 0, 0}}});
    System sys(s, start, 20.0, true);
    sys.start_energy_account();
    const double ke0 = sys.kinetic_energy();
    int in_contact = 0;
    bool touched = false;
    for (int step = 0; step < 1000000; ++step) {
        sys.advance(1);
        const double r = wall ? sys.z()[0] - sys.bottom_z() : std::abs(sys.x()[1] - sys.x()[0]);
        if (r < 1.0) {
            ++in_contact;
            touched = true;
        } else if (touched && r > 1.0 + 2.0 * v * s.dt) {
            break;
        }
    }
    const double after = wall ? std::abs(sys.vz()[0]) : std::abs(sys.vx()[1] - sys.vx()[0]);
    const EnergyAccount e = sys.energy_account();
    CHECK(e.input() == 0.0);
    CHECK(e.elastic_end == 0.0);
    return {after / v, in_contact * s.dt, ke0 - sys.kinetic_energy(), e.dissipated};
}

constexpr double phases[] = {0.0, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9};
constexpr double speeds[] = {0.2, 1.0, 5.0};

}  // namespace

TEST_CASE("hertz: the dimensionless collision: tau_c = 3.21807 undamped, and the damping found gives e_n") {
    CHECK(tau_undamped == doctest::Approx(3.2180654597).epsilon(1e-10));
    const HertzCollision undamped = hertz_collision(0.0);
    CHECK(undamped.restitution == doctest::Approx(1.0).epsilon(1e-12));
    CHECK(undamped.duration == doctest::Approx(tau_undamped).epsilon(1e-11));
    double previous_alpha = 0.0;
    for (const double e : {0.99, 0.9, 0.5, 0.1, 0.01}) {
        CAPTURE(e);
        const double alpha = hertz_damping(e);
        CHECK(alpha > previous_alpha);  // more damping for less restitution
        previous_alpha = alpha;
        CHECK(hertz_collision(alpha).restitution == doctest::Approx(e).epsilon(1e-10));
        // The integration converged: half the step changes nothing that matters.
        CHECK(hertz_collision(alpha, 5e-4).restitution == doctest::Approx(e).epsilon(1e-10));
        CHECK(hertz_collision(alpha, 5e-4).duration == doctest::Approx(hertz_collision(alpha).duration).epsilon(1e-10));
    }
    CHECK(hertz_damping(1.0) == 0.0);
    // The scene: c_h = alpha sqrt(k_h m_eff) for both kinds of contact, k_h = stiffness^(3/2) p d^(1/2),
    // t_c of two flowing spheres at the relative speed V = 1.
    const Scene s = hertz_scene(0.9, 0.02);
    const double m = std::numbers::pi / 6.0;
    CHECK(s.k_n == doctest::Approx(1e6));
    CHECK(s.hertz_alpha == hertz_damping(0.9));
    CHECK(s.c_pp == doctest::Approx(s.hertz_alpha * std::sqrt(s.k_n * m / 2)));
    CHECK(s.c_pw == doctest::Approx(s.hertz_alpha * std::sqrt(s.k_n * m)));
    CHECK(s.contact_time == doctest::Approx(hertz_collision(s.hertz_alpha).duration * std::pow(m / 2 / s.k_n, 0.4)));
    CHECK(s.dt == doctest::Approx(0.02 * s.contact_time));
    // With friction: the tangential spring and dashpot of the linear law at the secant
    // stiffness k_h delta_0^(1/2) = stiffness p d (here p = 2: k_h = 2e6).
    SceneParams f;
    f.contact_law = ContactLaw::hertz;
    f.friction = 0.3;
    f.pressure = 2.0;
    const Scene sf = make_scene(f);
    CHECK(sf.k_n == doctest::Approx(2e6));
    CHECK(sf.k_t == doctest::Approx(2.0 / 7.0 * 2e4));
    CHECK(sf.ct_pp == doctest::Approx(0.5 * 2.0 * sf.zeta * std::sqrt(2e4 * m / 2)));
    CHECK(sf.ct_pw == doctest::Approx(0.5 * 2.0 * sf.zeta * std::sqrt(2e4 * m)));
    CHECK(sf.inertia == doctest::Approx(m / 10));
}

TEST_CASE("hertz: an undamped collision lasts t_c = 3.21807 (m_eff/k_h)^(2/5) v^(-1/5) and returns its speed") {
    const Scene s = hertz_scene(1.0, 0.005);
    const double m = std::numbers::pi / 6.0;
    for (const bool wall : {false, true}) {
        const double m_eff = wall ? m : m / 2;
        for (const double v : speeds) {
            CAPTURE(wall);
            CAPTURE(v);
            const double t_c = tau_undamped * std::pow(m_eff / s.k_n, 0.4) * std::pow(v, -0.2);
            CHECK(t_c == doctest::Approx(hertz_contact_time(s.k_n, 0.0, m_eff, v)).epsilon(1e-10));
            for (const double phase : {0.0, 0.5}) {
                const Collision c = collide(s, wall, v, phase);
                CHECK(std::abs(c.duration - t_c) <= s.dt + 1e-12);
                CHECK(std::abs(c.restitution - 1.0) < 1e-4);
            }
        }
    }
}

TEST_CASE("hertz: restitution e_n at every impact speed, between spheres and against a plane, converging with dt") {
    for (const bool wall : {false, true}) {
        for (const double e : {0.1, 0.5, 0.9, 0.99}) {
            // dt = t_c/50 at V (an impact at 5 V lasts 0.72 of it, 36 steps) and t_c/200: the
            // error falls as dt^2 (measured worst: 1.6e-3 and 9e-5, at e_n = 0.5, 5 V).
            for (auto [fraction, tolerance] : {std::pair{0.02, 2e-3}, std::pair{0.005, 1.5e-4}}) {
                const Scene s = hertz_scene(e, fraction);
                for (const double v : speeds) {
                    double worst = 0.0;
                    for (const double phase : phases) worst = std::max(worst, std::abs(collide(s, wall, v, phase).restitution - e));
                    CAPTURE(wall);
                    CAPTURE(e);
                    CAPTURE(fraction);
                    CAPTURE(v);
                    CAPTURE(worst);
                    CHECK(worst < tolerance);
                }
            }
        }
    }
}

TEST_CASE("hertz: the peak overlap of an impact is (5 m_eff v^2 / (4 k_h))^(2/5), and auto stiffness keeps the prediction at its bound") {
    const Scene s = hertz_scene(1.0, 0.005);
    const double m = std::numbers::pi / 6.0;
    for (const double v : speeds) {
        CAPTURE(v);
        // Onto the plane (m_eff = m), undamped: the largest overlap the system saw.
        const WallLattice lat(s.params.wall_nx, s.params.wall_ny);
        const WallSite w = lat.site(0, 0, 0.0);
        System sys(s, particles({{{w.x, w.y, 1.0 + 5.0 * v * s.dt, 0, 0, -v}}}), 20.0, true);
        StepSums sums;
        sys.advance(std::llround(3.0 * hertz_contact_time(s.k_n, 0.0, m, v) / s.dt), sums);
        CHECK(sums.max_overlap == doctest::Approx(std::pow(1.25 * m * v * v / s.k_n, 0.4)).epsilon(1e-4));
    }
    // The scene's prediction: the approach (2 + e) 2 pi f A stopped by the Hertz spring,
    // plus the static overlap of the load on one wall sphere, (p (sqrt 3/2) / k_h)^(2/3).
    SceneParams p;
    p.contact_law = ContactLaw::hertz;
    p.pressure = 1.0;
    p.frequency = 10.0;
    p.amplitude = 2.0;
    p.dt_fraction = 0.02;
    const double k_h = std::pow(1e4, 1.5), approach = 2.9 * 2.0 * std::numbers::pi * 20.0;
    const double expected = std::pow(1.25 * m * approach * approach / k_h, 0.4) + std::pow(std::sqrt(3.0) / 2.0 / k_h, 2.0 / 3.0);
    CHECK(predicted_peak_overlap(p, k_h) == doctest::Approx(expected).epsilon(1e-12));
    CHECK(predicted_peak_overlap(p, make_scene(p).k_n) == doctest::Approx(expected).epsilon(1e-12));
    CHECK(expected > p.max_overlap);  // too soft for the corner at 1e4
    p.auto_stiffness = true;
    const Scene raised = make_scene(p);
    CHECK(raised.k_n > k_h);
    CHECK(predicted_peak_overlap(p, raised.k_n) == doctest::Approx(p.max_overlap).epsilon(1e-9));
    CHECK(predicted_peak_overlap(p, raised.k_n) <= p.max_overlap);
    CHECK(stiffness_setting(raised) == doctest::Approx(std::cbrt(raised.k_n * raised.k_n)));
    CHECK(stiffness_setting(make_scene(SceneParams{.contact_law = ContactLaw::hertz, .pressure = 4.0})) == doctest::Approx(1e4));
    // Where 1e4 is enough, auto keeps it.
    p.frequency = 0.0;
    p.amplitude = 0.0;
    CHECK(make_scene(p).k_n == doctest::Approx(k_h));
}

TEST_CASE("hertz: a collision's dissipation is the kinetic energy it loses") {
    for (const bool wall : {false, true}) {
        for (const double e : {0.1, 0.5, 0.9}) {
            double worst[2] = {0.0, 0.0};
            for (int k = 0; k < 2; ++k) {
                const Scene s = hertz_scene(e, k == 0 ? 0.02 : 0.01);
                for (const double phase : {0.0, 0.15, 0.3, 0.5, 0.7, 0.85}) {
                    const Collision c = collide(s, wall, 1.0, phase);
                    worst[k] = std::max(worst[k], std::abs(c.dissipated - c.lost) / c.lost);
                }
            }
            CAPTURE(wall);
            CAPTURE(e);
            CAPTURE(worst[0]);
            CAPTURE(worst[1]);
            CHECK(worst[0] < 2e-3);  // 0.14 % at most at t_c/50
            CHECK(worst[1] < worst[0] / 3.0);  // about as dt^2
        }
    }
}

TEST_CASE("hertz: the elastic energy is 2/5 k_h delta^(5/2), the integral of the force") {
    const Scene s = hertz_scene(0.9, 0.02);
    const HertzSpringDashpot law{s.k_n, s.c_pp, s.dt};
    for (const double delta : {1e-4, 1e-3, 1e-2}) {
        CAPTURE(delta);
        // Simpson's rule on the static force (v_n = 0: the dashpot gives nothing).
        const int n = 1000;
        double integral = 0.0;
        for (int i = 0; i <= n; ++i) {
            const double w = (i == 0 || i == n) ? 1.0 : (i % 2 == 1 ? 4.0 : 2.0);
            integral += w * law.normal_force(delta * i / n, 0.0);
        }
        integral *= delta / n / 3.0;
        CHECK(law.elastic_energy(delta) == doctest::Approx(integral).epsilon(1e-6));
        CHECK(law.normal_force(delta, 0.0) == doctest::Approx(s.k_n * std::pow(delta, 1.5)).epsilon(1e-14));
    }
    // Out of reach: exactly zero; the dashpot inside a contact -c delta^(1/4) v_n to O(dt^2).
    CHECK(law.normal_force(-0.01, -1.0) == 0.0);
    CHECK(law.dissipation(-0.01, -1.0) == 0.0);
    const double delta = 1e-3, vn = -0.5;
    CHECK(law.normal_force(delta, vn) - law.normal_force(delta, 0.0) ==
          doctest::Approx(-s.c_pp * std::pow(delta, 0.25) * vn).epsilon(1e-4));
}

TEST_CASE("hertz: friction: an oblique impact sliding throughout loses mu (1 + e_n) v_n of its tangential speed") {
    // A sphere onto a flat plane (one contact through frictional_segment, the plane's
    // record right below the sphere), as in test_friction.cpp, with the Hertz normal law;
    // the Coulomb limit mu |F_n| on it.
    const double m = std::numbers::pi / 6.0, R = 0.5, mu = 0.1, e = 0.9;
    const Scene s = hertz_scene(e, 0.005);
    const double dt = s.dt;
    const HertzSpringDashpot normal{s.k_n, s.c_pw, dt};
    const TangentialSpring tangential{2.0 / 7.0 * 1e4, 0.5 * 2.0 * damping_ratio(e) * std::sqrt(1e4 * m), mu, dt};
    SphereOnPlane<HertzSpringDashpot> sphere(normal, tangential, 0.0);
    sphere.x = Vec4{0.0, 0.0, 0.5 + 0.01, 0.0};
    sphere.v = Vec4{2.0, 0.0, -1.0, 0.0};
    sphere.start();
    sphere.advance(0.2);
    const Vec4 x = sphere.x, v = sphere.v, w = sphere.w;
    CHECK(x[2] > 0.5);  // left the plane
    CAPTURE(v[0]);
    CAPTURE(v[2]);
    CHECK(std::abs(v[2] - e) < 1e-3);
    CHECK(std::abs(v[0] - (2.0 - mu * (1.0 + e))) < 2e-3);
    CHECK(std::abs(w[1] * R - 2.5 * mu * (1.0 + e)) < 5e-3);
}

TEST_CASE("hertz: a vibrated sheared layer, frictionless and frictional: work in = dissipated + change of kinetic and elastic energy, to 0.2 %") {
    for (const double friction : {0.0, 0.3}) {
        CAPTURE(friction);
        SceneParams p = vibrated_layer();
        p.contact_law = ContactLaw::hertz;
        p.particles = 400;
        p.friction = friction;
        const Scene scene = make_scene(p);
        System s(scene);
        s.advance(std::llround(3.0 / scene.dt));
        s.start_energy_account();
        s.advance(std::llround(4.0 / scene.dt));
        const Health h = s.health();
        CHECK(h.ok(scene));
        const EnergyAccount e = s.energy_account();
        CAPTURE(e.work_bottom);
        CAPTURE(e.work_shear);
        CAPTURE(e.dissipated);
        CAPTURE(e.elastic_end - e.elastic_start);
        CAPTURE(e.imbalance());
        CHECK(e.work_bottom > 0.0);
        CHECK(e.work_shear > 0.0);
        CHECK(e.dissipated > 0.0);
        CHECK(e.elastic_end > 0.0);
        CHECK(std::abs(e.imbalance()) < 0.002 * e.dissipated);  // 0.10 % frictionless, 0.04 % frictional at t_c/50
    }
}

TEST_CASE("hertz: a restored Hertz system continues bit for bit") {
    SceneParams p = vibrated_layer();
    p.contact_law = ContactLaw::hertz;
    const Scene scene = make_scene(p);
    System a(scene);
    a.advance(1500);
    System b(scene);
    b.restore(a.save());
    a.advance(800);
    b.advance(800);
    bool same = a.top_z() == b.top_z() && a.top_vz() == b.top_vz();
    for (int i = 0; i < a.size(); ++i) same = same && a.x()[i] == b.x()[i] && a.vz()[i] == b.vz()[i] && a.fz()[i] == b.fz()[i];
    CHECK(same);
}
