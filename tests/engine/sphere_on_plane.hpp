// A sphere on a flat plane for the contact tests: one contact through the pair loop
// (frictional_segment) whose partner record stays right below the sphere, so that the
// normal is vertical and the contact point is that of a plane, integrated with velocity
// Verlet as System does (spins included). Any normal law beside a TangentialSpring.
// And TwoSpheres: two free spheres through the same loop, integrated alike.
#pragma once

#include <cmath>
#include <cstdint>
#include <numbers>
#include <vector>

#include "engine/pair_loop.hpp"
#include "engine/scene.hpp"

namespace vibroshear::testing {

// A contact list of one entry between records 0 and 1 (history slot 0), for the contact
// tests that run frictional_segment on two records.
inline ContactList one_contact() {
    ContactList c;
    c.i = {0};
    c.j = {32};  // record 1's offset (offsets count 32 bytes a record, see record_at)
    c.sx = {0};
    c.sy = {0};
    c.source = {0};
    c.wall_begin = 0;
    c.size = 1;
    return c;
}

template <class Normal>
struct SphereOnPlane {
    double m = std::numbers::pi / 6.0, inertia = m / 10.0, g = 0.0, dt = 0.0;
    Normal normal;
    TangentialSpring tangential;
    Vec4 x{}, v{}, w{};              // centre, velocity, spin
    std::vector<PairRecord> rec = std::vector<PairRecord>(2);
    std::vector<ForceTorque> sums = std::vector<ForceTorque>(2);  // force and torque per record
    std::vector<Spin> spin = std::vector<Spin>(2);   // predicted and drift spins per record
    std::vector<Vec4> drift = std::vector<Vec4>(2);
    std::vector<Vec4> history = std::vector<Vec4>(1, Vec4{0, 0, 0, -1e300});
    ContactList contact;
    std::int64_t step = 0;
    Vec4 f{}, t{};  // force and torque of the last evaluation

    // A normal law against the (infinitely heavy) plane and a tangential spring, both at
    // the time step dt; gravity g along -z.
    SphereOnPlane(Normal n, TangentialSpring t, double gravity)
        : g(gravity), dt(n.dt), normal(n), tangential(t), contact(one_contact()) {}
    // u, s: the predicted velocity and spin; the drift's are v and w.
    void evaluate(const Vec4& u, const Vec4& s) {  // by reference: no ABI note in the no-SIMD build
        rec[0].r = x;
        rec[0].u = u;
        rec[1].r = Vec4{x[0], x[1], -0.5, 0.0};  // the plane z = 0 below the sphere
        rec[1].u = Vec4{0, 0, 0, 0};
        spin[0] = Spin{s, w};
        drift[0] = v;
        sums[0] = sums[1] = ForceTorque{};
        double dissipated = 0.0;
        frictional_segment<false>(normal, tangential, contact, 0, 1, 1.0 + dt * 10.0, rec.data(), spin.data(), drift.data(),
                                  sums.data(), history.data(), static_cast<double>(step), 1e9, 1e9, dissipated);
        f = sums[0].f + Vec4{0, 0, -m * g, 0};
        t = sums[0].t;
    }
    void start() { evaluate(v, w); }
    void advance(double time) {
        const auto steps = std::llround(time / dt);
        for (std::int64_t s = 0; s < steps; ++s) {
            v += 0.5 * dt / m * f;
            w += 0.5 * dt / inertia * t;
            x += dt * v;
            ++step;
            evaluate(v + 0.5 * dt / m * f, w + 0.5 * dt / inertia * t);
            v += 0.5 * dt / m * f;
            w += 0.5 * dt / inertia * t;
        }
    }
    // Resting on the plane: at the static overlap m g / k_n (a linear law).
    void rest_at(double x0) { x = Vec4{x0, 0.0, 0.5 - m * g / normal.k, 0.0}; }
};

// Two free spheres (records 0 and 1) through one contact of frictional_segment,
// integrated as SphereOnPlane: the dashpots see the predicted velocities and spins.
struct TwoSpheres {
    double m = std::numbers::pi / 6.0, inertia = m / 10.0, dt = 0.0;
    LinearSpringDashpot normal;
    TangentialSpring tangential;
    Vec4 x[2] = {}, v[2] = {}, w[2] = {};  // centres, velocities, spins
    Vec4 f[2] = {}, t[2] = {};              // forces and torques of the last evaluation
    std::vector<PairRecord> rec = std::vector<PairRecord>(2);
    std::vector<ForceTorque> sums = std::vector<ForceTorque>(2);
    std::vector<Spin> spin = std::vector<Spin>(2);
    std::vector<Vec4> drift = std::vector<Vec4>(2);
    std::vector<Vec4> history = std::vector<Vec4>(1, Vec4{0, 0, 0, -1e300});
    ContactList contact = one_contact();
    std::int64_t step = 0;

    TwoSpheres(LinearSpringDashpot n, TangentialSpring ts) : dt(n.dt), normal(n), tangential(ts) {}
    void evaluate(bool predicted) {
        for (int q = 0; q < 2; ++q) {
            rec[q].r = x[q];
            rec[q].u = predicted ? v[q] + 0.5 * dt / m * f[q] : v[q];
            spin[q] = Spin{predicted ? w[q] + 0.5 * dt / inertia * t[q] : w[q], w[q]};
            drift[q] = v[q];
            sums[q] = ForceTorque{};
        }
        double dissipated = 0.0;
        frictional_segment<false>(normal, tangential, contact, 0, 1, 1.0 + 10.0 * dt, rec.data(), spin.data(), drift.data(),
                                  sums.data(), history.data(), static_cast<double>(step), 1e9, 1e9, dissipated);
        for (int q = 0; q < 2; ++q) {
            f[q] = sums[q].f;
            t[q] = sums[q].t;
        }
    }
    void start() { evaluate(false); }
    void advance(double time) {
        for (std::int64_t s = 0, steps = std::llround(time / dt); s < steps; ++s) {
            for (int q = 0; q < 2; ++q) {
                v[q] += 0.5 * dt / m * f[q];
                w[q] += 0.5 * dt / inertia * t[q];
                x[q] += dt * v[q];
            }
            ++step;
            evaluate(true);
            for (int q = 0; q < 2; ++q) {
                v[q] += 0.5 * dt / m * f[q];
                w[q] += 0.5 * dt / inertia * t[q];
            }
        }
    }
};

// The linear law of stiffness k_n and restitution e_n against the plane (m_eff = m), with
// k_t = 2/7 k_n and c_t = c_t_fraction c_n, at dt = t_c / dt_divisor.
inline SphereOnPlane<LinearSpringDashpot> linear_on_plane(double k_n, double restitution, double mu, double gravity,
                                                          double c_t_fraction = 0.5, double dt_divisor = 50.0) {
    const double m = std::numbers::pi / 6.0;
    const double c = 2.0 * damping_ratio(restitution) * std::sqrt(k_n * m);
    const double dt = contact_time(k_n, c, m) / dt_divisor;
    return {LinearSpringDashpot{k_n, c, dt}, TangentialSpring{2.0 / 7.0 * k_n, c_t_fraction * c, mu, dt}, gravity};
}

}  // namespace vibroshear::testing
