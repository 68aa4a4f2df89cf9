// Frictional spheres (docs/model.md §2): the Cundall-Strack contact against analytic
// results, and its history through the system's list builds, re-sorts and checkpoints.
//
// The analytic cases are a sphere on a flat plane (sphere_on_plane.hpp); oblique impacts
// (on a plane, and of two free spheres) against the numbers LAMMPS gives for them.
#include <doctest/doctest.h>

#include <cmath>
#include <cstdint>
#include <numbers>
#include <vector>

#include "helpers.hpp"
#include "sphere_on_plane.hpp"

using namespace vibroshear;
using namespace vibroshear::testing;


TEST_CASE("friction: a sphere with backspin slides to rest where Coulomb friction stops it") {
    // v0 along x with backspin w0 R = -5/2 v0: friction mu g decelerates both together,
    // so the sphere stops (v = w = 0) after v0/(mu g), having slid v0^2 / (2 mu g).
    const double mu = 0.3, g = 1.0, v0 = 1.0;
    auto s = linear_on_plane(1e4, 0.5, mu, g);
    s.rest_at(0.0);
    s.v = Vec4{v0, 0, 0, 0};
    s.w = Vec4{0, -2.5 * v0 / 0.5, 0, 0};
    s.start();
    s.advance(v0 / (mu * g) + 2.0);
    const double stop = v0 * v0 / (2.0 * mu * g);
    CAPTURE(s.x[0]);
    CHECK(std::abs(s.x[0] - stop) < 2e-3 * stop);
    CHECK(std::abs(s.v[0]) < 1e-3 * v0);
    CHECK(std::abs(s.w[1]) * 0.5 < 1e-3 * v0);
}

TEST_CASE("friction: a sphere thrown without spin slides, then rolls without slip at 5/7 of its speed") {
    // Sliding: dv/dt = -mu g, dw/dt = mu g m R / I, until v = w R at t* = 2 v0 / (7 mu g);
    // then v = 5/7 v0 for good (no rolling resistance).
    const double mu = 0.3, g = 1.0, v0 = 1.0, R = 0.5;
    auto s = linear_on_plane(1e4, 0.5, mu, g);
    s.rest_at(0.0);
    s.v = Vec4{v0, 0, 0, 0};
    s.start();
    const double t_roll = 2.0 * v0 / (7.0 * mu * g), T = 3.0;
    s.advance(T);
    const double x_roll = v0 * t_roll - 0.5 * mu * g * t_roll * t_roll;
    const double x_expected = x_roll + 5.0 / 7.0 * v0 * (T - t_roll);
    CAPTURE(s.v[0]);
    CAPTURE(s.w[1]);
    CHECK(std::abs(s.v[0] - 5.0 / 7.0 * v0) < 1e-3 * v0);
    CHECK(std::abs(s.v[0] - s.w[1] * R) < 1e-4 * v0);  // rolling: the contact point at rest
    CHECK(std::abs(s.x[0] - x_expected) < 2e-3 * x_expected);
}

TEST_CASE("friction: oblique impacts, sliding and sticking, against the known tangential restitution") {
    const double R = 0.5;
    SUBCASE("sliding throughout: the tangential impulse is mu times the normal one") {
        // e_n = 0.9, mu = 0.1, v_t = 2, v_n = -1: the contact point keeps sliding, so the
        // centre loses mu (1 + e_n) |v_n| of its tangential speed and spins up by
        // 5/2 of that over R.
        const double mu = 0.1, e = 0.9;
        auto s = linear_on_plane(1e4, e, mu, 0.0);
        s.x = Vec4{0.0, 0.0, 0.5 + 0.01, 0.0};
        s.v = Vec4{2.0, 0.0, -1.0, 0.0};
        s.start();
        s.advance(0.2);
        CHECK(s.x[2] > 0.5);  // left the plane
        CAPTURE(s.v[0]);
        CHECK(std::abs(s.v[2] - e) < 1e-3);
        CHECK(std::abs(s.v[0] - (2.0 - mu * (1.0 + e))) < 1e-3);
        CHECK(std::abs(s.w[1] * R - 2.5 * mu * (1.0 + e)) < 2.5e-3);
    }
    SUBCASE("sticking throughout: k_t = 2/7 k_n reverses the contact point's tangential velocity") {
        // mu large, no damping: the tangential spring of a sphere is an oscillator of
        // frequency sqrt(k_t (1/m + R^2/I)) = sqrt(7/2 k_t/m), equal to the normal one for
        // k_t = 2/7 k_n: the contact lasts half a tangential period, which reverses the
        // contact point's velocity (tangential restitution beta = 1).
        auto s = linear_on_plane(1e4, 1.0, 10.0, 0.0, 0.0);
        s.x = Vec4{0.0, 0.0, 0.5 + 0.01, 0.0};
        s.v = Vec4{0.3, 0.0, -1.0, 0.0};
        s.start();
        s.advance(0.2);
        const double before = 0.3, after = s.v[0] - s.w[1] * R;  // contact point: v + n x (R w) with n = z
        CAPTURE(after);
        CHECK(std::abs(s.v[2] - 1.0) < 1e-3);
        CHECK(std::abs(after / before + 1.0) < 1e-4);  // (5 % off were the spring stretched by the full-step velocities)
        // The angular momentum about the contact point is conserved: m v_x R - I w_y.
        CHECK(std::abs((s.m * s.v[0] * R + s.inertia * s.w[1]) - s.m * before * R) < 1e-9);
    }
}

TEST_CASE("friction: oblique impacts, partly sliding, as LAMMPS's pair granular law gives them") {
    // The same impacts in LAMMPS (20220106, fix wall/gran granular hooke + linear_history,
    // damping velocity, the same k_n, k_t, c_n, c_t = c_n / 2 and dt; printed by
    // tools/lammps/oblique_impact.py): the sphere's v_x, v_z, w_y after 0.2 time units.
    // The two differ by the dashpot velocity (LAMMPS's half-step one, vibroshear's
    // predicted full-step one), by far less than these tolerances; a law that differed
    // (the Coulomb limit, the dashpot, the torque arm) would not.
    struct Impact {
        double vt, mu, vx, vz, wy;
    };
    const Impact lammps[] = {{0.5, 0.5, 0.237807, 0.899782, 1.310967},
                             {1.0, 0.5, 0.476233, 0.899782, 2.618837},
                             {0.2, 0.5, 0.095278, 0.899782, 0.523611},
                             {2.0, 0.1, 1.809918, 0.899782, 0.950408}};
    for (const Impact& l : lammps) {
        CAPTURE(l.vt);
        CAPTURE(l.mu);
        auto s = linear_on_plane(1e4, 0.9, l.mu, 0.0);
        s.x = Vec4{0.0, 0.0, 0.5 + 0.01, 0.0};
        s.v = Vec4{l.vt, 0.0, -1.0, 0.0};
        s.start();
        s.advance(0.2);
        CHECK(std::abs(s.v[0] - l.vx) < 2e-3 * l.vt);
        CHECK(std::abs(s.v[2] - l.vz) < 2e-4);
        CHECK(std::abs(s.w[1] - l.wy) < 2e-3 * std::abs(l.wy));
    }
}

TEST_CASE("friction: an oblique impact of two free spheres, as LAMMPS's pair granular law gives it") {
    // Sphere 0 comes in at (v_t, 0, -1) from (b, 0, 1.01) onto sphere 1 at rest: both
    // free (m_eff = m/2 in c_n), through frictional_segment, integrated as System does
    // (the dashpots see the predicted velocities and spins). LAMMPS's numbers (pair
    // granular, hooke + linear_history, damping velocity, `tools/lammps/oblique_impact.py
    // --spheres`): sphere 0's v_x, v_z, w_y after 0.2 time units; sphere 1 takes the rest
    // of the momentum.
    struct Impact {
        double vt, b, vx, vz, wy;
    };
    const Impact lammps[] = {{0.5, 0.3, 0.548463, -0.238337, 1.058254}, {1.0, 0.0, 0.748836, -0.061537, 1.328575}};
    const double m = std::numbers::pi / 6.0, k = 1e4, meff = m / 2.0;
    const double c = 2.0 * damping_ratio(0.9) * std::sqrt(k * meff), dt = contact_time(k, c, meff) / 50.0;
    for (const Impact& l : lammps) {
        CAPTURE(l.vt);
        CAPTURE(l.b);
        TwoSpheres s{LinearSpringDashpot{k, c, dt}, TangentialSpring{2.0 / 7.0 * k, 0.5 * c, 0.5, dt}};
        s.x[0] = Vec4{l.b, 0, 1.01, 0};
        s.v[0] = Vec4{l.vt, 0, -1.0, 0};
        s.start();
        s.advance(0.2);
        const Vec4* v = s.v;
        const Vec4* w = s.w;
        CHECK(std::abs(v[0][0] - l.vx) < 2e-3 * l.vt);
        CHECK(std::abs(v[0][2] - l.vz) < 2e-3);
        CHECK(std::abs(w[0][1] - l.wy) < 2e-3 * l.wy);
        CHECK(std::abs((v[0][0] + v[1][0]) - l.vt) < 1e-12);  // momentum
        CHECK(std::abs((v[0][2] + v[1][2]) + 1.0) < 1e-12);
    }
}

namespace {

SceneParams frictional_layer(double mu = 0.5) {
    SceneParams p = vibrated_layer();
    p.friction = mu;
    return p;
}

bool same_histories(const std::vector<System::ContactHistory>& a, const std::vector<System::ContactHistory>& b) {
    if (a.size() != b.size()) return false;
    for (std::size_t k = 0; k < a.size(); ++k)
        if (a[k].key != b[k].key || a[k].x != b[k].x || a[k].y != b[k].y || a[k].z != b[k].z) return false;
    return true;
}

bool same_frictional_state(const System& a, const System& b) {
    if (a.step() != b.step() || a.top_z() != b.top_z() || a.Fx_top() != b.Fx_top()) return false;
    for (int i = 0; i < a.size(); ++i)
        if (a.x()[i] != b.x()[i] || a.vx()[i] != b.vx()[i] || a.vz()[i] != b.vz()[i] || a.spin(i) != b.spin(i)) return false;
    return same_histories(a.histories(), b.histories());
}

}  // namespace

TEST_CASE("friction: histories belong to the contact, not to a list entry: a rebuild and re-sort keep them bit for bit") {
    const Scene scene = make_scene(frictional_layer());
    System s(scene);
    s.advance(std::llround(3.0 / scene.dt));
    const auto before = s.histories();
    REQUIRE(before.size() > 100);  // a dense layer: many contacts, most of them sticking
    const double x0 = s.x()[0];
    s.rebuild_neighbours();         // re-sorts the spheres by cell and rebuilds every list
    CHECK(same_histories(s.histories(), before));
    // The re-sort did reorder the spheres (otherwise the test would prove nothing).
    bool moved = false;
    for (int i = 0; i < s.size(); ++i) moved = moved || s.x()[i] != x0;
    CHECK(moved);
}

TEST_CASE("friction: a restored frictional system continues bit for bit (spins, torques, histories)") {
    const Scene scene = make_scene(frictional_layer());
    System a(scene);
    a.advance(std::llround(2.0 / scene.dt) + 7);  // between list builds
    const SystemState saved = a.save();
    REQUIRE(!saved.history_key.empty());
    a.advance(1500);
    System b(scene);
    b.restore(saved);
    b.advance(1500);
    CHECK(same_frictional_state(a, b));
    CHECK(a.rebuilds() == b.rebuilds());
    // A frictional state does not restore into a frictionless scene.
    SceneParams plain = frictional_layer(0.0);
    System c(make_scene(plain));
    CHECK_THROWS_WITH_AS(c.restore(saved), "checkpoint: a frictional state, but the scene is frictionless", std::invalid_argument);
}

TEST_CASE("friction: a frictionless scene keeps no history, spin or torque") {
    SceneParams p = frictional_layer(0.0);
    const Scene scene = make_scene(p);
    System a(scene);
    p.tangential_stiffness = 0.5;  // no effect without friction
    System b(make_scene(p));
    a.advance(800);
    b.advance(800);
    CHECK(!a.frictional());
    CHECK(a.histories().empty());
    CHECK(a.spin(0) == Eigen::Vector3d::Zero());
    CHECK(a.save().tag.empty());
    CHECK(same_frictional_state(a, b));
    // And costs no memory for them: the frictional system holds more.
    System f(make_scene(frictional_layer()));
    CHECK(f.bytes() > a.bytes());
}

TEST_CASE("friction: the sheared frictional layer spins and closes its energy balance") {
    const Scene scene = make_scene(frictional_layer());
    System s(scene);
    s.advance(std::llround(2.0 / scene.dt));
    s.start_energy_account();
    StepSums sums;
    s.advance(std::llround(3.0 / scene.dt), sums);
    const EnergyAccount e = s.energy_account();
    CAPTURE(e.imbalance());
    CAPTURE(e.dissipated);
    CHECK(e.dissipated > 0.0);
    CHECK(std::abs(e.imbalance()) < 0.002 * e.dissipated);  // 0.02 % at t_c/50
    double spin = 0.0;
    for (int i = 0; i < s.size(); ++i) spin = std::max(spin, s.spin(i).norm());
    CHECK(spin > 0.1);
    CHECK(s.health().ok(scene));
}
