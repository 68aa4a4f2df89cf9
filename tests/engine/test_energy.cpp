// The energy account (EnergyAccount): a collision's dissipation is the kinetic energy it
// loses, a vibrated sheared layer's balance closes, and keeping the account does not
// change a run.
#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "helpers.hpp"

using namespace vibroshear;
using namespace vibroshear::testing;

namespace {

struct Collision {
    double lost;        // kinetic energy lost
    double dissipated;  // by the dashpots, as the account counts it
    double expected;    // (1 - e^2) times the kinetic energy of the relative motion
    double relative;    // that kinetic energy
};

// Two spheres head on along x (relative speed 1, m_eff = m/2), or one onto the resting
// plane along z (speed 1, m_eff = m), started a fraction `phase` of a step apart, the
// energy account started.
System head_on(const Scene& s, bool wall, double phase) {
    const WallLattice lat(s.params.wall_nx, s.params.wall_ny);
    const WallSite w = lat.site(0, 0, 0.0);
    const ParticleState start =
        wall ? particles({{{w.x, w.y, 1.1 + phase * s.dt, 0, 0, -1.0}}})
             : particles({{{5.0, 3.0, 10.0, 0.5, 0, 0}}, {{6.2 + 2 * phase * s.dt, 3.0, 10.0, -0.5, 0, 0}}});
    System sys(s, start, 20.0, true);
    sys.start_energy_account();
    return sys;
}

// head_on, run until apart.
Collision collide(const Scene& s, bool wall, double phase) {
    System sys = head_on(s, wall, phase);
    const double ke0 = sys.kinetic_energy();
    bool touched = false;
    for (int step = 0; step < 100000; ++step) {
        sys.advance(1);
        const bool overlapping = wall ? sys.z()[0] - sys.bottom_z() < 1.0 + 2 * s.dt
                                      : std::abs(sys.x()[1] - sys.x()[0]) < 1.0 + 2 * s.dt;
        if (overlapping) touched = true;
        else if (touched) break;
    }
    const EnergyAccount e = sys.energy_account();
    CHECK(e.input() == 0.0);
    CHECK(e.elastic_end == 0.0);
    const double e_n = s.params.restitution;
    const double relative = wall ? 0.5 * s.mass : 0.5 * (0.5 * s.mass);  // (m_eff / 2) v_rel^2, v_rel = 1
    return {ke0 - sys.kinetic_energy(), e.dissipated, (1.0 - e_n * e_n) * relative, relative};
}

constexpr double phases[] = {0.0, 0.15, 0.3, 0.5, 0.7, 0.85};

}  // namespace

TEST_CASE("a collision's dissipation is the kinetic energy it loses, (1 - e^2) of the relative motion's") {
    for (const bool wall : {false, true}) {
        for (const double e : {0.1, 0.5, 0.9}) {
            CAPTURE(wall);
            CAPTURE(e);
            // The account's error relative to the energy lost, worst over the phases, at
            // dt = t_c/50 and t_c/100: small, and falling about as dt^2.
            double worst[2] = {0.0, 0.0};
            for (int k = 0; k < 2; ++k) {
                const Scene s = scene_with(e, k == 0 ? 0.02 : 0.01);
                for (const double phase : phases) {
                    const Collision c = collide(s, wall, phase);
                    CAPTURE(phase);
                    CHECK(std::abs(c.lost - c.expected) < 0.01 * c.relative);  // restitution within 0.5 %
                    worst[k] = std::max(worst[k], std::abs(c.dissipated - c.lost) / c.lost);
                }
            }
            CAPTURE(worst[0]);
            CAPTURE(worst[1]);
            CHECK(worst[0] < 2.5e-3);  // O(dt^2): 0.18 % at most (e_n = 0.9 against a wall) at t_c/50
            CHECK(worst[1] < worst[0] / 3.0);
        }
    }
}

// Velocity Verlet's own energy error in one contact: the spring's work over the steps,
// each step's force times the displacement over the step around it, against the elastic
// energy it stores, zero before and after. Inside a contact these telescope; what is left
// is the kink where the contact starts and ends, (k/2) (delta_M delta_(M+1) -
// delta_m delta_(m-1)) over the first and last overlapping steps m and M: O(dt^2) of
// the collision's energy, lost at the start, given back at the end.
TEST_CASE("the account is exact: a collision's imbalance is velocity Verlet's energy error where the contact starts and ends") {
    for (const bool wall : {false, true}) {
        for (const double e : {0.1, 0.5, 0.9, 1.0}) {
            for (const double fraction : {0.05, 0.02}) {
                const Scene s = scene_with(e, fraction);
                for (const double phase : phases) {
                    CAPTURE(wall);
                    CAPTURE(e);
                    CAPTURE(fraction);
                    CAPTURE(phase);
                    System sys = head_on(s, wall, phase);
                    auto overlap = [&] { return wall ? 1.0 - (sys.z()[0] - sys.bottom_z()) : 1.0 - (sys.x()[1] - sys.x()[0]); };
                    std::vector<double> delta = {overlap()};
                    while (delta.size() < 100000 && !(delta.back() < -0.05 && *std::max_element(delta.begin(), delta.end()) > 0.0)) {
                        sys.advance(1);
                        delta.push_back(overlap());
                    }
                    // The spring's work: sum over the overlapping steps n of k delta_n (-(delta_(n+1) - delta_(n-1))/2).
                    double work = 0.0;
                    for (std::size_t n = 1; n + 1 < delta.size(); ++n)
                        if (delta[n] > 0.0) work -= s.k_n * delta[n] * 0.5 * (delta[n + 1] - delta[n - 1]);
                    const EnergyAccount a = sys.energy_account();
                    REQUIRE(a.elastic_end == 0.0);
                    // imbalance = -(spring work + change of elastic energy), to rounding.
                    CAPTURE(a.imbalance());
                    CAPTURE(work);
                    CHECK(std::abs(a.imbalance() + work) < 1e-12 * s.mass);
                    // and that error, O(dt^2), is at most 0.47 % of the collision's energy at t_c/20
                    // and 0.074 % at t_c/50 (the worst phase).
                    CHECK(std::abs(work) < (fraction > 0.03 ? 6e-3 : 1e-3) * 0.5 * s.mass);
                }
            }
        }
    }
}

TEST_CASE("a vibrated sheared layer: work in = dissipated + change of kinetic and elastic energy, to 0.2 %") {
    for (const double gravity : {0.0, 0.5}) {
        CAPTURE(gravity);
        SceneParams p = vibrated_layer();
        p.particles = 400;
        p.gravity = gravity;
        const Scene scene = make_scene(p);
        System s(scene);
        s.advance(std::llround(3.0 / scene.dt));  // compressed and vibrated
        s.start_energy_account();
        s.advance(std::llround(4.0 / scene.dt));
        const EnergyAccount e = s.energy_account();
        CAPTURE(e.work_bottom);
        CAPTURE(e.work_shear);
        CAPTURE(e.work_load);
        CAPTURE(e.work_gravity);
        CAPTURE(e.dissipated);
        CAPTURE(e.kinetic_end - e.kinetic_start);
        CAPTURE(e.elastic_end - e.elastic_start);
        CAPTURE(e.imbalance());
        CHECK(e.steps == std::llround(4.0 / scene.dt));
        CHECK(e.work_bottom > 0.0);  // the vibration feeds the layer
        CHECK(e.work_shear > 0.0);   // so does the shear
        CHECK(e.dissipated > 0.0);
        CHECK((gravity > 0.0) == (e.work_gravity != 0.0));
        CHECK(std::abs(e.imbalance()) < 0.002 * e.dissipated);  // 0.06 to 0.07 % at t_c/50
    }
}

TEST_CASE("keeping the account changes nothing in the run, and a checkpoint carries it on bit for bit") {
    // With and without gravity, a vibrated layer and a fast gas (wide skin and margin).
    for (const double gravity : {0.5, 0.0}) {
        for (const bool gas : {true, false}) {
            CAPTURE(gravity);
            CAPTURE(gas);
            SceneParams p = vibrated_layer();
            p.gravity = gravity;
            if (gas) {
                p.particles = 600;
                p.stiffness = 1e4;
                p.frequency = 2.0;
                p.amplitude = 2.0;
            }
            const Scene scene = make_scene(p);
            System plain(scene), kept(scene);
            kept.start_energy_account();
            StepSums a, b;
            for (int block = 0; block < 6; ++block) {
                plain.advance(1000, a);
                kept.advance(1000, b);
            }
            bool same = a.H == b.H && a.Fx_top == b.Fx_top && a.power == b.power && plain.top_z() == kept.top_z() &&
                        plain.top_vz() == kept.top_vz() && plain.rebuilds() == kept.rebuilds() &&
                        plain.contact_builds() == kept.contact_builds();
            for (int i = 0; i < plain.size(); ++i)
                same = same && plain.x()[i] == kept.x()[i] && plain.vz()[i] == kept.vz()[i] && plain.fz()[i] == kept.fz()[i];
            CHECK(same);
        }
    }
    const Scene scene = make_scene(vibrated_layer());
    System kept(scene);
    kept.start_energy_account();
    CHECK(kept.energy_account_on());
    CHECK(!System(scene).energy_account_on());
    kept.advance(1500);
    // Saved and restored midway, the account goes on as if never interrupted.
    System restored(scene);
    restored.restore(kept.save());
    CHECK(restored.energy_account_on());
    kept.advance(700);
    restored.advance(700);
    const EnergyAccount x = kept.energy_account(), y = restored.energy_account();
    CHECK(x.steps == 2200);
    CHECK(x.steps == y.steps);
    CHECK(x.dissipated == y.dissipated);
    CHECK(x.work_bottom == y.work_bottom);
    CHECK(x.work_shear == y.work_shear);
    CHECK(x.work_load == y.work_load);
    CHECK(x.kinetic_end == y.kinetic_end);
    CHECK(x.elastic_end == y.elastic_end);
}

namespace {

// A corner scene of the study's grid, small (300 spheres, 8 x 6 walls).
SceneParams corner(double p, double f, double A, double e) {
    SceneParams s;
    s.particles = 300;
    s.wall_nx = 8;
    s.wall_ny = 6;
    s.pressure = p;
    s.frequency = f;
    s.amplitude = A;
    s.restitution = e;
    return s;
}

// Runs `transient` d/V, then keeps the account over `window` d/V: finite, every sphere
// between the planes, and the balance closed to 0.2 % of what flows through (0.005 to
// 0.11 % at the corners below, t_c/50).
void check_window(System& s, double transient, double window) {
    const double dt = s.scene().dt;
    s.advance(std::llround(transient / dt));
    s.start_energy_account();
    s.advance(std::llround(window / dt));
    const Health h = s.health();
    CHECK(h.finite);
    CHECK(h.escaped == 0);
    const EnergyAccount e = s.energy_account();
    const double flow = std::max(std::abs(e.input()), e.dissipated);
    CAPTURE(e.input());
    CAPTURE(e.dissipated);
    CAPTURE(e.kinetic_end - e.kinetic_start);
    CAPTURE(e.elastic_end - e.elastic_start);
    CAPTURE(e.imbalance() / flow);
    CHECK(flow > 0.0);
    CHECK(std::abs(e.imbalance()) < 0.002 * flow);
}

}  // namespace

TEST_CASE("the hard corners stay finite, keep every sphere between the planes and close their energy balance") {
    SUBCASE("p = 100, f = 10, A = 2 (the plane at 126 V), e_n = 0.9, 0.05 and 1") {
        for (const double e : {0.9, 0.05, 1.0}) {
            CAPTURE(e);
            System s(make_scene(corner(100, 10, 2, e)));
            check_window(s, 0.3, 0.2);  // two periods
        }
    }
    SUBCASE("p = 1, f = 10, A = 2 with auto stiffness") {
        SceneParams p = corner(1, 10, 2, 0.9);
        p.auto_stiffness = true;
        System s(make_scene(p));
        check_window(s, 0.1, 0.1);  // one period (k_n = 3e6 p d: 160 000 steps per d/V)
    }
    SUBCASE("a very dilute layer: 30 spheres, f = 1, A = 1") {
        SceneParams p = corner(1, 1, 1, 0.9);
        p.particles = 30;
        System s(make_scene(p));
        check_window(s, 2.0, 4.0);
    }
    SUBCASE("a jammed start: 300 spheres packed at 0.5 with overlaps up to 0.15 d, from t = 0") {
        const Scene scene = make_scene(corner(1, 1, 0.5, 0.9));
        // Random sequential placement with centres at least 0.85 d apart (periodic in x, y).
        Random rng(7);
        ParticleState start;
        while (start.x.size() < 300) {
            const double x = rng.uniform(0, scene.Lx), y = rng.uniform(0, scene.Ly), z = rng.uniform(0.55, 7.45);
            bool free = true;
            for (std::size_t j = 0; j < start.x.size() && free; ++j) {
                double dx = x - start.x[j], dy = y - start.y[j];
                dx -= scene.Lx * std::round(dx / scene.Lx);
                dy -= scene.Ly * std::round(dy / scene.Ly);
                const double dz = z - start.z[j];
                free = dx * dx + dy * dy + dz * dz >= 0.85 * 0.85;
            }
            if (!free) continue;
            start.x.push_back(x); start.y.push_back(y); start.z.push_back(z);
            start.vx.push_back(0.0); start.vy.push_back(0.0); start.vz.push_back(0.0);
        }
        System s(scene, start, 8.0);
        CHECK(s.elastic_energy() > 0.0);
        check_window(s, 0.0, 3.0);
    }
}
