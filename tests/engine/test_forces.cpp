// The summed forces of the engine (SIMD force pass, contact list, force ring, Newton
// pass, wall lattice) against a brute-force sum of the scalar contact law over every
// pair of spheres and every wall sphere.
#include <doctest/doctest.h>

#include <cmath>
#include <vector>

#include "helpers.hpp"

using namespace vibroshear;
using namespace vibroshear::testing;

namespace {

double min_image(double d, double L) { return d - L * std::round(d / L); }

struct Forces {
    std::vector<double> x, y, z, scale;  // on each sphere, and the sum of its terms' magnitudes
    double Fx_top = 0, Fz_top = 0, Fz_bottom = 0, plane_scale = 0;
};

// Every pair and every wall sphere, with the law's scalar form; the dashpot sees the
// velocities vx, vy, vz (the engine's dashpot velocity equals v at a start).
Forces brute_force(const System& s, const std::vector<double>& vx, const std::vector<double>& vy,
                   const std::vector<double>& vz, double top_vz) {
    const Scene& sc = s.scene();
    const LinearSpringDashpot pair{sc.k_n, sc.c_pp, sc.dt}, wall{sc.k_n, sc.c_pw, sc.dt};
    const int n = s.size();
    Forces f;
    f.x.assign(n, 0.0); f.y.assign(n, 0.0); f.z.assign(n, -sc.mass * sc.params.gravity); f.scale.assign(n, 0.0);
    const auto x = s.x(), y = s.y(), z = s.z();
    auto add = [&](int i, double gx, double gy, double gz) {
        f.x[i] += gx; f.y[i] += gy; f.z[i] += gz;
        f.scale[i] += std::abs(gx) + std::abs(gy) + std::abs(gz);
    };
    for (int i = 0; i < n; ++i)
        for (int j = i + 1; j < n; ++j) {
            const double dx = min_image(x[i] - x[j], sc.Lx), dy = min_image(y[i] - y[j], sc.Ly), dz = z[i] - z[j];
            const double r = std::sqrt(dx * dx + dy * dy + dz * dz);
            if (r >= 2.0) continue;
            const double nx = dx / r, ny = dy / r, nz = dz / r;
            const double vn = (vx[i] - vx[j]) * nx + (vy[i] - vy[j]) * ny + (vz[i] - vz[j]) * nz;
            const double fn = pair.normal_force(1.0 - r, vn);
            add(i, fn * nx, fn * ny, fn * nz);
            add(j, -fn * nx, -fn * ny, -fn * nz);
        }
    const WallLattice& lat = s.lattice();
    for (const bool top : {false, true}) {
        const double x0 = top ? s.top_x() : 0.0, wz = top ? s.top_z() : s.bottom_z();
        const double wvx = top ? sc.params.shear_speed : 0.0, wvz = top ? top_vz : 0.0;
        for (int i = 0; i < n; ++i)
            for (int jj = 0; jj < lat.ny(); ++jj)
                for (int ii = 0; ii < lat.nx(); ++ii) {
                    const WallSite w = lat.site(ii, jj, x0);
                    const double dx = min_image(x[i] - w.x, sc.Lx), dy = min_image(y[i] - w.y, sc.Ly), dz = z[i] - wz;
                    const double r = std::sqrt(dx * dx + dy * dy + dz * dz);
                    if (r >= 2.0) continue;
                    const double nx = dx / r, ny = dy / r, nz = dz / r;
                    const double vn = (vx[i] - wvx) * nx + vy[i] * ny + (vz[i] - wvz) * nz;
                    const double fn = wall.normal_force(1.0 - r, vn);
                    add(i, fn * nx, fn * ny, fn * nz);
                    if (top) { f.Fx_top -= fn * nx; f.Fz_top -= fn * nz; }
                    else f.Fz_bottom -= fn * nz;
                    f.plane_scale += std::abs(fn);
                }
    }
    return f;
}

// Each sphere's force to 1e-12 of the sum of its terms' magnitudes (the engine sums in
// another order and takes 1/r from a refined estimate), the planes' likewise.
void check_forces(const System& s, const Forces& f) {
    int bad = 0;
    double worst = 0.0;
    for (int i = 0; i < s.size(); ++i) {
        const double tol = 1e-12 * (f.scale[i] + 1.0);
        const double err = std::max({std::abs(s.fx()[i] - f.x[i]), std::abs(s.fy()[i] - f.y[i]), std::abs(s.fz()[i] - f.z[i])});
        worst = std::max(worst, err / tol);
        if (err > tol) ++bad;
    }
    CHECK_MESSAGE(bad == 0, "worst error / tolerance " << worst);
    const double tol = 1e-12 * (f.plane_scale + 1.0);
    CHECK(std::abs(s.Fx_top() - f.Fx_top) <= tol);
    CHECK(std::abs(s.Fz_top() - f.Fz_top) <= tol);
    CHECK(std::abs(s.Fz_bottom() - f.Fz_bottom) <= tol);
}

}  // namespace

TEST_CASE("the summed forces equal a brute-force sum of the law over every pair and wall sphere") {
    for (const double gravity : {0.0, 0.7}) {
        for (std::uint64_t seed : {11u, 12u}) {
            SceneParams p;
            p.particles = 1500;  // many force chunks, rows cut at chunk ends, all SIMD tails
            p.restitution = 0.6;
            p.gravity = gravity;
            const Scene scene = make_scene(p);
            // Dense and overlapping, every sphere moving: springs and dashpots, pairs
            // across periodic images, spheres against both planes.
            ParticleState init = random_particles(1500, scene, 0.1, 6.9, 1.0, seed);
            const std::vector<double> vx = init.vx, vy = init.vy, vz = init.vz;
            const System s(scene, std::move(init), 7.0, true);
            // Sorting may reorder the spheres: compare against the system's own order.
            std::vector<double> svx(s.vx().begin(), s.vx().end()), svy(s.vy().begin(), s.vy().end()),
                svz(s.vz().begin(), s.vz().end());
            CHECK(s.neighbours().pairs() > 4000);
            check_forces(s, brute_force(s, svx, svy, svz, 0.0));
        }
    }
}

TEST_CASE("while a sheared, vibrated layer runs, the forces stay those of a brute-force sum") {
    // e_n = 1: the forces are functions of the positions alone, so they can be checked
    // at any step from the public state, across list and contact-list rebuilds.
    const Scene scene = make_scene(vibrated_layer(1.0));
    System s(scene);
    const std::vector<double> zero(s.size(), 0.0);
    for (int block = 0; block < 25; ++block) {
        s.advance(211);
        check_forces(s, brute_force(s, zero, zero, zero, 0.0));
    }
    CHECK(s.rebuilds() > 5);
}

TEST_CASE("a fast vibrated gas: wider skin, every contact still listed, forces exact, a restored state continues bit for bit") {
    // f = 2, A = 2: the plane hits at 25 V, spheres fly at tens of V, so the lists widen
    // their skin (choose_skin) and the contact list its margin.
    SceneParams p;
    p.particles = 600;
    p.wall_nx = 10;
    p.wall_ny = 8;
    p.restitution = 1.0;  // forces from positions alone, checkable from the public state
    p.frequency = 2.0;
    p.amplitude = 2.0;
    const Scene scene = make_scene(p);
    System s(scene);
    s.advance(std::llround(3.0 / scene.dt));  // into the gas
    const std::vector<double> zero(s.size(), 0.0);
    double widest = 0.0;
    for (int block = 0; block < 12; ++block) {
        s.advance(37);
        widest = std::max(widest, s.skin());
        check_forces(s, brute_force(s, zero, zero, zero, 0.0));
    }
    CHECK(widest > scene.params.skin);
    // Checkpoint and restore into a new system: both continue identically.
    const SystemState saved = s.save();
    System t(scene);
    t.restore(saved);
    CHECK(t.skin() == s.skin());
    s.advance(500);
    t.advance(500);
    bool same = true;
    for (int i = 0; i < s.size(); ++i)
        same = same && s.x()[i] == t.x()[i] && s.z()[i] == t.z()[i] && s.vx()[i] == t.vx()[i] && s.fz()[i] == t.fz()[i];
    CHECK(same);
    CHECK(s.top_z() == t.top_z());
}

TEST_CASE("entries at the edge of their own half-step reach keep their dashpot's share, and beyond it give exact zeros") {
    // The reach pass keeps an entry while r < 1 + dt (|u_i| + |u_j|) / 2 (the records'
    // reach pads), not while within twice the fastest sphere's reach: pairs just inside
    // and just outside their own reach, head on, against a sphere at rest and against a
    // wall sphere, beside a fast sphere that sets the global bound 20 times wider. At the
    // start (the pads from the dashpot velocities), and after a step of free flight into
    // the same gaps (the pads kick_drift writes).
    SceneParams p;
    p.particles = 9;
    p.restitution = 0.5;
    const Scene scene = make_scene(p);
    const double v = 2.0, dt = scene.dt, z = 6.0;
    const WallSite w = System(scene, particles({{1.0, 1.0, 3.0, 0.0, 0.0, 0.0}}), 12.0, true).lattice().site(0, 0, 0.0);
    REQUIRE(scene.Lx > 16.0);
    REQUIRE(scene.Ly > 10.0);
    for (const int flight : {0, 1}) {
        CAPTURE(flight);
        // The gaps after `flight` steps (closing at 2 v head on, at v otherwise).
        const double head_on = 2.0 * v * dt * flight, one_moving = v * dt * flight;
        const ParticleState init = particles({
            {5.0, 5.0, z, v, 0.0, 0.0}, {6.0 + 0.9 * dt * v + head_on, 5.0, z, -v, 0.0, 0.0},   // head on, inside
            {5.0, 9.0, z, v, 0.0, 0.0}, {6.0 + 1.1 * dt * v + head_on, 9.0, z, -v, 0.0, 0.0},   // head on, outside
            {11.0, 5.0, z, v, 0.0, 0.0}, {12.0 + 0.9 * dt * v / 2 + one_moving, 5.0, z, 0.0, 0.0, 0.0},  // one at rest
            {w.x, w.y, 1.0 + 0.9 * dt * v / 2 + one_moving, 0.0, 0.0, -v},                  // onto a wall sphere
            {11.0, 9.0, z, 0.0, 0.0, 0.0}, {15.0, 2.0, z, 0.0, 20.0 * v, 0.0},              // alone; the fast one
        });
        System s(scene, init, 12.0, true);
        // The dashpot velocities: the starting ones (no sphere has a force before the step).
        const std::vector<double> svx(s.vx().begin(), s.vx().end()), svy(s.vy().begin(), s.vy().end()),
            svz(s.vz().begin(), s.vz().end());
        if (flight > 0) {
            for (int i = 0; i < s.size(); ++i) REQUIRE(s.fx()[i] == 0.0);
            const std::int64_t builds = s.rebuilds();
            s.advance(flight);
            REQUIRE(s.rebuilds() == builds);  // the same order of spheres
        }
        const Forces f = brute_force(s, svx, svy, svz, 0.0);
        check_forces(s, f);
        int pushed = 0, engine_pushed = 0;  // spheres with a force, by the brute force and by the engine
        for (int i = 0; i < s.size(); ++i) {
            pushed += (f.x[i] != 0.0 || f.z[i] != 0.0) ? 1 : 0;
            engine_pushed += (s.fx()[i] != 0.0 || s.fz()[i] != 0.0) ? 1 : 0;
        }
        CHECK(pushed == 5);  // the two inside pairs and the sphere on the wall: the cases are at the edge
        CHECK(engine_pushed == 5);
        CHECK(s.Fz_bottom() != 0.0);
    }
}
