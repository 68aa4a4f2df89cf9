// The planes: the shearing plane as a rigid body under the load p Lx Ly, the
// vibrating plane's prescribed motion, and a short run of the default scene.
#include <doctest/doctest.h>

#include <cmath>
#include <cstdint>
#include <numbers>

#include "helpers.hpp"

using namespace vibroshear;
using namespace vibroshear::testing;

TEST_CASE("with no grains in reach the shearing plane accelerates at exactly -p Lx Ly / M") {
    for (double p : {1.0, 10.0, 100.0}) {
        CAPTURE(p);
        SceneParams sp;
        sp.pressure = p;
        const Scene s = make_scene(sp);
        System sys(s, particles({{{5.0, 3.0, 2.0, 0, 0, 0}}}), 30.0, false);
        const int steps = 2000;
        sys.advance(steps);
        const double a = -s.load / s.plane_mass, t = steps * s.dt;
        CHECK(sys.top_vz() == doctest::Approx(a * t).epsilon(1e-12));
        CHECK(sys.top_z() == doctest::Approx(30.0 + 0.5 * a * t * t).epsilon(1e-12));
        CHECK(sys.Fz_top() == 0.0);
        CHECK(sys.top_x() == doctest::Approx(std::fmod(t, s.Lx)).epsilon(1e-12));
    }
}

TEST_CASE("in a compressed layer at rest the mean Fz on both planes balances p Lx Ly") {
    SceneParams sp;
    sp.particles = 500;
    sp.wall_nx = 10;
    sp.wall_ny = 8;
    sp.restitution = 0.3;   // settles fast
    sp.shear_speed = 0.0;   // at rest
    sp.stiffness = 1e3;
    const Scene s = make_scene(sp);
    System sys(s);
    // Settle: the layer compacts (H from 9.2 to about 6.9 d) in avalanches whose timing
    // depends on the microstate (done by t = 70 in one trajectory, t = 100 in another;
    // meanwhile the forces are off by up to 1.4e-3), so wait until H has stayed put.
    double last_H = 0.0;
    int still = 0;
    for (int window = 0; window < 40 && still < 2; ++window) {
        StepSums w;
        sys.advance(std::llround(10.0 / s.dt), w);
        const double H = w.H / static_cast<double>(w.steps);
        still = std::abs(H - last_H) < 1e-4 ? still + 1 : 0;
        last_H = H;
    }
    REQUIRE(still == 2);  // at rest within t = 400
    StepSums sums;
    sys.advance(std::llround(20.0 / s.dt), sums);
    const double n = static_cast<double>(sums.steps);
    CHECK(sums.Fz_top / n == doctest::Approx(s.load).epsilon(2e-4));     // grains push the top plane up
    CHECK(sums.Fz_bottom / n == doctest::Approx(-s.load).epsilon(2e-4)); // ... and the bottom one down
    CHECK(sys.health().ok(s));
}

TEST_CASE("the vibrating plane follows z_b = A sin(2 pi f t)") {
    SceneParams sp;
    sp.particles = 10;
    sp.frequency = 0.7;
    sp.amplitude = 1.5;
    const Scene s = make_scene(sp);
    System sys(s);
    for (int k = 0; k < 5; ++k) {
        sys.advance(333);
        const double t = sys.time();
        CHECK(sys.bottom_z() == doctest::Approx(1.5 * std::sin(2 * std::numbers::pi * 0.7 * t)).epsilon(1e-12));
    }
}

TEST_CASE("a restarted vibration (the kicked start): the plane's height continuous, its velocity jumps to 2 pi f A") {
    SceneParams sp;
    sp.particles = 10;
    sp.frequency = 0.7;
    sp.amplitude = 1.5;
    Scene s = make_scene(sp);
    const double w = 2 * std::numbers::pi * 0.7, a = 1.5;
    const std::int64_t at = 1234;  // a restart step, not whole periods
    s.vibration_restart = static_cast<double>(at) * s.dt;
    const double tr = s.vibration_restart;
    REQUIRE(std::abs(std::sin(w * tr)) > 0.01);
    // Before the restart: A sin(omega t); at it the height is continuous and the velocity
    // jumps from A omega cos(omega t_r) to A omega; after it A sin(omega t_r) + A sin(omega (t - t_r)).
    CHECK(s.vibration_z(tr - s.dt) == doctest::Approx(a * std::sin(w * (tr - s.dt))).epsilon(1e-12));
    CHECK(s.vibration_vz(tr - s.dt) == doctest::Approx(a * w * std::cos(w * (tr - s.dt))).epsilon(1e-12));
    CHECK(s.vibration_z(tr) == doctest::Approx(a * std::sin(w * tr)).epsilon(1e-12));
    CHECK(s.vibration_vz(tr) == doctest::Approx(a * w).epsilon(1e-12));
    const double t = tr + 2.0;
    CHECK(s.vibration_z(t) == doctest::Approx(a * std::sin(w * tr) + a * std::sin(w * 2.0)).epsilon(1e-12));
    CHECK(s.vibration_vz(t) == doctest::Approx(a * w * std::cos(w * 2.0)).epsilon(1e-12));
    // The mean velocity over a step is the height's change over it, across the restart too.
    for (const double c : {tr - 3 * s.dt, tr - 0.5 * s.dt, tr, tr + 0.5 * s.dt, tr + 7 * s.dt}) {
        CAPTURE(c - tr);
        const double change = (s.vibration_z(c + s.dt) - s.vibration_z(c - s.dt)) / (2 * s.dt);
        CHECK(s.vibration_mean_vz(c, s.dt) == doctest::Approx(change).epsilon(1e-9));
    }
    // The engine moves the plane so.
    System sys(s);
    sys.advance(at + 500);
    CHECK(sys.bottom_z() == doctest::Approx(s.vibration_z(sys.time())).epsilon(1e-12));
    CHECK(std::abs(sys.bottom_z() - a * std::sin(w * sys.time())) > 0.01);  // not the unrestarted motion
    // Without a restart the motion is exactly A sin(omega t), bit for bit.
    const Scene plain = make_scene(sp);
    REQUIRE(plain.vibration_restart == 0.0);
    for (const double c : {0.0, 0.3, tr, 17.1}) {
        CHECK(plain.vibration_z(c) == a * std::sin(plain.omega * c));
        CHECK(plain.vibration_vz(c) == a * plain.omega * std::cos(plain.omega * c));
    }
}

TEST_CASE("gravity: a free sphere falls at g - without gravity the same sphere stays at rest") {
    SceneParams sp;
    sp.gravity = 0.5;
    sp.shear_speed = 0.0;
    const Scene s = make_scene(sp);
    System sys(s, particles({{{5.0, 3.0, 10.0, 0, 0, 0}}}), 30.0, true);
    sys.advance(1000);
    const double t = 1000 * s.dt;
    CHECK(sys.vz()[0] == doctest::Approx(-0.5 * t).epsilon(1e-12));
    CHECK(sys.z()[0] == doctest::Approx(10.0 - 0.25 * t * t).epsilon(1e-12));
    sp.gravity = 0.0;
    System still(make_scene(sp), particles({{{5.0, 3.0, 10.0, 0, 0, 0}}}), 30.0, true);
    still.advance(1000);
    CHECK(still.vz()[0] == 0.0);
}

TEST_CASE("a short run of the default scene keeps every sphere between the planes and every value finite") {
    SceneParams sp;  // N = 3150, p = 1, f = 0
    const Scene s = make_scene(sp);
    System sys(s);
    for (int block = 0; block < 10; ++block) {
        StepSums sums;
        sys.advance(1000, sums);
        const Health h = sys.health();
        CHECK(h.problem(s) == "");
        CHECK(std::isfinite(sums.H));
        CHECK(std::isfinite(sums.Fx_top));
    }
    CHECK(sys.H() < s.initial_height);  // the load compresses the layer
    CHECK(sys.bytes() < 2u * 1024u * 1024u);
}
