// Size dispersity (SceneParams::dispersity): unequal spheres' collisions (momentum,
// restitution e_n, contact time of their m_eff), the placement (no overlaps, diameters
// uniform in [1 - w/2, 1 + w/2]), every contact found for the largest spheres, a
// dispersed layer's energy balance, and checkpoints.
#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <numbers>

#include "helpers.hpp"

using namespace vibroshear;
using namespace vibroshear::testing;

namespace {

Scene dispersed_scene(double width, double restitution, double dt_fraction, ContactLaw law = ContactLaw::linear) {
    SceneParams p;
    p.dispersity = width;
    p.restitution = restitution;
    p.dt_fraction = dt_fraction;
    p.contact_law = law;
    p.particles = 2;
    return make_scene(p);
}

struct Collision {
    double restitution;  // |relative normal speed after| / |before|
    double duration;     // time with overlap > 0
    double momentum;     // |change of the total momentum| (x)
};

// Spheres of diameters d1 and d2 head on along x at relative speed 1, or (d2 = 0) one of
// diameter d1 falling at speed 1 onto wall sphere (0, 0) of the resting plane.
Collision collide(const Scene& s, double d1, double d2, double phase) {
    const double gap = 0.1 + phase * s.dt;
    const bool wall = d2 == 0.0;
    const WallLattice lat(s.params.wall_nx, s.params.wall_ny);
    const WallSite w = lat.site(0, 0, 0.0);
    ParticleState start = wall ? particles({{{w.x, w.y, 0.5 * (d1 + 1.0) + gap, 0, 0, -1.0}}})
                               : particles({{{5.0, 3.0, 10.0, 0.5, 0, 0}}, {{5.0 + 0.5 * (d1 + d2) + gap, 3.0, 10.0, -0.5, 0, 0}}});
    start.d = wall ? std::vector<double>{d1} : std::vector<double>{d1, d2};
    System sys(s, start, 20.0, true);
    CHECK(sys.mass(0) == doctest::Approx(std::numbers::pi / 6.0 * d1 * d1 * d1));
    const double contact = wall ? 0.5 * (d1 + 1.0) : 0.5 * (d1 + d2);
    const double p0 = sys.momentum()[0];
    int in_contact = 0;
    bool touched = false;
    for (int step = 0; step < 1000000; ++step) {
        sys.advance(1);
        const double r = wall ? sys.z()[0] - sys.bottom_z() : std::abs(sys.x()[1] - sys.x()[0]);
        if (r < contact) {
            ++in_contact;
            touched = true;
        } else if (touched) {
            break;
        }
    }
    const double after = wall ? std::abs(sys.vz()[0]) : std::abs(sys.vx()[1] - sys.vx()[0]);
    return {after, in_contact * s.dt, wall ? 0.0 : std::abs(sys.momentum()[0] - p0)};
}

constexpr double phases[] = {0.0, 0.2, 0.4, 0.6, 0.8};

// The brute-force elastic energy of every overlapping pair and sphere-wall contact.
double brute_force_elastic_energy(const System& sys) {
    const Scene& s = sys.scene();
    const HertzSpringDashpot hertz{s.k_n, 0.0, s.dt};
    const LinearSpringDashpot linear{s.k_n, 0.0, s.dt};
    auto energy = [&](double overlap) {
        return s.params.contact_law == ContactLaw::hertz ? hertz.elastic_energy(overlap) : linear.elastic_energy(overlap);
    };
    const auto d = sys.diameters();
    double e = 0.0;
    auto image = [](double x, double L) { return x - L * std::round(x / L); };
    for (int i = 0; i < sys.size(); ++i) {
        for (int j = i + 1; j < sys.size(); ++j) {
            const double dx = image(sys.x()[i] - sys.x()[j], s.Lx), dy = image(sys.y()[i] - sys.y()[j], s.Ly);
            const double dz = sys.z()[i] - sys.z()[j];
            const double r = std::sqrt(dx * dx + dy * dy + dz * dz), contact = 0.5 * (d[i] + d[j]);
            if (r < contact) e += energy(contact - r);
        }
        for (int w = 0; w < sys.lattice().size(); ++w) {
            const WallSite site = sys.lattice().site(w % sys.lattice().nx(), w / sys.lattice().nx(), 0.0);
            for (const auto [x0, z0] : {std::pair{0.0, sys.bottom_z()}, std::pair{sys.top_x(), sys.top_z()}}) {
                const double dx = image(sys.x()[i] - site.x - x0, s.Lx), dy = image(sys.y()[i] - site.y, s.Ly);
                const double dz = sys.z()[i] - z0;
                const double r = std::sqrt(dx * dx + dy * dy + dz * dz), contact = 0.5 * (d[i] + 1.0);
                if (r < contact) e += energy(contact - r);
            }
        }
    }
    return e;
}

SceneParams dispersed_layer(double width, double friction = 0.0) {
    SceneParams p = vibrated_layer();
    p.particles = 400;
    p.dispersity = width;
    p.friction = friction;
    return p;
}

}  // namespace

TEST_CASE("dispersity: two unequal spheres head on conserve momentum, rebound with e_n, touch for the t_c of their m_eff") {
    const double m = std::numbers::pi / 6.0;
    for (const double e : {0.5, 0.9}) {
        // dt from the shortest contact, two of the smallest spheres (0.7 d).
        const Scene s = dispersed_scene(0.6, e, 0.02);
        CHECK(s.min_diameter == doctest::Approx(0.7));
        CHECK(s.max_diameter == doctest::Approx(1.3));
        const double m_small = m * 0.343;
        CHECK(s.contact_time == doctest::Approx(contact_time(s.k_n, 2 * s.zeta * std::sqrt(s.k_n * m_small / 2), m_small / 2)));
        for (auto [d1, d2] : {std::pair{0.7, 1.3}, std::pair{1.3, 0.9}, std::pair{0.7, 0.7}}) {
            const double m1 = m * d1 * d1 * d1, m2 = m * d2 * d2 * d2, m_eff = m1 * m2 / (m1 + m2);
            const double t_c = contact_time(s.k_n, 2.0 * s.zeta * std::sqrt(s.k_n * m_eff), m_eff);
            for (const double phase : phases) {
                CAPTURE(e);
                CAPTURE(d1);
                CAPTURE(d2);
                CAPTURE(phase);
                const Collision c = collide(s, d1, d2, phase);
                CHECK(c.momentum < 1e-13);
                CHECK(std::abs(c.restitution - e) < 5e-3);
                CHECK(std::abs(c.duration - t_c) <= s.dt + 1e-12);
            }
        }
        // Against a wall sphere (d, infinitely heavy): m_eff = m_i.
        for (const double d1 : {0.7, 1.3}) {
            const double m1 = m * d1 * d1 * d1;
            const double t_c = contact_time(s.k_n, 2.0 * s.zeta * std::sqrt(s.k_n * m1), m1);
            for (const double phase : phases) {
                CAPTURE(d1);
                const Collision c = collide(s, d1, 0.0, phase);
                CHECK(std::abs(c.restitution - e) < 5e-3);
                CHECK(std::abs(c.duration - t_c) <= s.dt + 1e-12);
            }
        }
    }
}

TEST_CASE("dispersity: with the Hertz law too, unequal spheres rebound with e_n") {
    const Scene s = dispersed_scene(0.6, 0.7, 0.02, ContactLaw::hertz);
    for (auto [d1, d2] : {std::pair{0.7, 1.3}, std::pair{1.3, 0.0}}) {
        for (const double phase : phases) {
            CAPTURE(d1);
            CAPTURE(d2);
            const Collision c = collide(s, d1, d2, phase);
            CHECK(c.momentum < 1e-13);
            CHECK(std::abs(c.restitution - 0.7) < 2e-3);
        }
    }
}

TEST_CASE("dispersity: the placement has no overlaps and its diameters are uniform in [1 - w/2, 1 + w/2]") {
    SceneParams p;
    p.dispersity = 0.5;
    p.wall_nx = 10;
    p.wall_ny = 8;
    p.particles = 2000;
    const Scene s = make_scene(p);
    const System sys(s);
    const auto d = sys.diameters();
    REQUIRE(d.size() == 2000u);
    double sum = 0.0, sum2 = 0.0;
    int below = 0;
    for (const double x : d) {
        CHECK(x >= 0.75);
        CHECK(x <= 1.25);
        sum += x;
        sum2 += (x - 1.0) * (x - 1.0);
        below += x < 1.0 ? 1 : 0;
    }
    const double n = 2000.0, w = 0.5;
    // Mean 1, variance w^2/12, half below 1: each within 4 of its standard errors.
    CHECK(std::abs(sum / n - 1.0) < 4.0 * w / std::sqrt(12.0 * n));
    CHECK(std::abs(sum2 / n - w * w / 12.0) < 4.0 * (w * w / 12.0) * std::sqrt(0.8 / n));
    CHECK(std::abs(below / n - 0.5) < 4.0 * 0.5 / std::sqrt(n));
    CHECK(sys.health().max_overlap <= 0.0);  // no contact at all, with walls included
    CHECK(brute_force_elastic_energy(sys) == 0.0);
    bool masses = true;  // m_i = pi/6 d_i^3 (rho_p = 1)
    for (int i = 0; i < sys.size(); ++i) masses = masses && sys.mass(i) == doctest::Approx(std::numbers::pi / 6.0 * d[i] * d[i] * d[i]);
    CHECK(masses);
    // A scene without dispersity has no diameters.
    CHECK(System(make_scene(SceneParams{.particles = 50, .wall_nx = 10, .wall_ny = 8})).diameters().empty());
}

TEST_CASE("dispersity: a dispersed sheared layer finds every contact of its largest spheres and closes its energy balance") {
    for (const double friction : {0.0, 0.3}) {
        for (const ContactLaw law : {ContactLaw::linear, ContactLaw::hertz}) {
            CAPTURE(friction);
            CAPTURE(static_cast<int>(law));
            SceneParams p = dispersed_layer(0.8, friction);
            p.contact_law = law;
            const Scene scene = make_scene(p);
            System s(scene);
            s.advance(std::llround(3.0 / scene.dt));
            // Every overlapping pair and wall contact is in the lists (the Verlet cutoff,
            // the wall search and the contact list's margin reach the largest spheres).
            const double brute = brute_force_elastic_energy(s);
            CHECK(brute > 0.0);
            const double listed = s.elastic_energy() - (friction > 0.0 ? [&] {
                double t = 0.0;
                const TangentialSpring spring{scene.k_t, 0.0, friction, scene.dt};
                for (const auto& h : s.histories()) t += spring.elastic_energy({h.x, h.y, h.z});
                return t;
            }() : 0.0);
            CHECK(listed == doctest::Approx(brute).epsilon(1e-12));
            s.start_energy_account();
            s.advance(std::llround(4.0 / scene.dt));
            CHECK(s.health().ok(scene));
            const EnergyAccount e = s.energy_account();
            CAPTURE(e.dissipated);
            CAPTURE(e.imbalance());
            CHECK(e.work_bottom > 0.0);
            CHECK(e.dissipated > 0.0);
            CHECK(std::abs(e.imbalance()) < 0.002 * e.dissipated);  // 0.01 to 0.04 % at t_c/50
            CHECK(listed > 0.0);
        }
    }
}

TEST_CASE("dispersity: a strongly vibrated dispersed layer with gravity runs without blow-up") {
    SceneParams p = dispersed_layer(1.0);
    p.frequency = 2.0;
    p.amplitude = 2.0;
    p.gravity = 0.5;
    p.stiffness = 1e4;
    p.auto_stiffness = true;
    const Scene scene = make_scene(p);
    System s(scene);
    s.advance(std::llround(1.0 / scene.dt));  // two periods: the plane at 25 V
    const Health h = s.health();
    CAPTURE(h.problem(scene));
    CHECK(h.ok(scene));
    CHECK(h.max_overlap < p.max_overlap);
}

TEST_CASE("dispersity: a restored dispersed system continues bit for bit, frictionless and frictional") {
    for (const double friction : {0.0, 0.3}) {
        CAPTURE(friction);
        const Scene scene = make_scene(dispersed_layer(0.6, friction));
        System a(scene);
        a.advance(1700);
        const SystemState saved = a.save();
        CHECK(saved.diameter.size() == static_cast<std::size_t>(a.size()));
        System b(scene);
        b.restore(saved);
        StepSums sa, sb;
        a.advance(900, sa);
        b.advance(900, sb);
        bool same = a.top_z() == b.top_z() && a.top_vz() == b.top_vz() && sa.H == sb.H && sa.Fx_top == sb.Fx_top &&
                    a.rebuilds() == b.rebuilds() && a.contact_builds() == b.contact_builds();
        for (int i = 0; i < a.size(); ++i)
            same = same && a.x()[i] == b.x()[i] && a.vz()[i] == b.vz()[i] && a.fz()[i] == b.fz()[i] &&
                   a.diameters()[i] == b.diameters()[i];
        CHECK(same);
        // A state without diameters is refused by a dispersed scene, and the other way round.
        SystemState plain = saved;
        plain.diameter.clear();
        CHECK_THROWS_WITH(System(scene).restore(plain), doctest::Contains("no diameters"));
        SceneParams mono = dispersed_layer(0.0, friction);
        CHECK_THROWS_WITH(System(make_scene(mono)).restore(saved), doctest::Contains("has none"));
    }
}
