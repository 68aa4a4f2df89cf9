// Contact laws: small value types with one evaluation, written once for any vector
// width (engine/simd.hpp). The force kernels call it on 1, 4 or 8 pairs at a time.
#pragma once

#include <cmath>

#include "engine/records.hpp"
#include "engine/simd.hpp"

namespace vibroshear {

// Linear spring-dashpot on the overlap (docs/model.md §2):
//   F_n = (k delta - c v_n) n,  v_n = (v_i - v_j) . n  (negative when approaching).
// No clipping of the (slightly attractive) force at the end of a contact, so that the
// restitution of an isolated collision is exactly e_n (as LAMMPS gran/hooke).
// One instance per kind of contact: c depends on m_eff (m/2 between flowing spheres,
// m against a wall sphere, which is infinitely heavy for the contact).
//
// Time discretisation of the dashpot. Velocity Verlet applies the force sampled at a
// step for the whole step around it, [t - dt/2, t + dt/2]. The spring force is
// continuous at the start and end of a contact, but the dashpot's is not, so applying
// it for a whole step when the contact exists for part of it costs an O(dt) error in
// the restitution that depends on where the contact starts within a step (about
// zeta omega dt: 0.7 % for e_n = 0.5 at dt = t_c/50). Instead the dashpot's impulse
// over the step is taken as c times the change of the positive part of the overlap
// across [t - dt/2, t + dt/2], the overlap extrapolated with its rate -v_n:
//   F_dashpot = (c/dt) (max(0, delta + h) - max(0, delta - h)),  h = -v_n dt/2.
// Inside a contact (|h| < delta) this is exactly -c v_n; it differs only in the step
// where a contact begins or ends, where it gives that step the part of the impulse it
// deserves, even for a pair not yet (or no longer) overlapping at the sampled instant.
// The restitution error then falls as dt^2 whatever the phase (tests/engine/test_contact.cpp).
struct LinearSpringDashpot {
    double k = 0;       // stiffness k_n
    double c = 0;       // dashpot c_n = 2 zeta sqrt(k m_eff)
    double dt = 0;      // time step

    // Magnitude of the normal force along n (positive: repulsive), for an overlap
    // (negative: a gap) and normal velocity at the sampled instant; for one pair or for
    // a register of them (Ops: engine/simd.hpp). Branch-free; exactly zero for a pair
    // out of reach, overlap <= -|h|.
    template <class Ops, class V>
    V normal_force(const Ops& o, V overlap, V normal_velocity) const {
        const V zero = o.set1(0.0);
        const V h = o.mul(o.set1(-0.5 * dt), normal_velocity);
        const V ahead = o.add(overlap, h), behind = o.sub(overlap, h);
        const V spring = o.mul(o.set1(k), o.max(overlap, zero));
        const V dashpot = o.mul(o.set1(c / dt), o.sub(o.max(ahead, zero), o.max(behind, zero)));
        return o.add(spring, dashpot);
    }
    // Its two parts (for the energy account; normal_force is written out whole, so that
    // the compiler rounds it as one expression wherever it is inlined): the spring's,
    // k max(0, delta), and the dashpot's.
    template <class Ops, class V>
    V spring(const Ops& o, V overlap) const {
        return o.mul(o.set1(k), o.max(overlap, o.set1(0.0)));
    }
    template <class Ops, class V>
    V dashpot(const Ops& o, V overlap, V normal_velocity) const {
        const V zero = o.set1(0.0);
        const V h = o.mul(o.set1(-0.5 * dt), normal_velocity);
        const V ahead = o.add(overlap, h), behind = o.sub(overlap, h);
        return o.mul(o.set1(c / dt), o.sub(o.max(ahead, zero), o.max(behind, zero)));
    }
    double normal_force(double overlap, double normal_velocity) const {
        return normal_force(simd::Scalar{}, overlap, normal_velocity);
    }
    // The energy the dashpot dissipates over the step around the sampled instant, at the
    // dashpot velocity v_n: its force (the dashpot part above) times -v_n dt,
    //   c (max(0, delta + h) - max(0, delta - h)) (-v_n),  h = -v_n dt/2.
    // Inside a contact this is c v_n^2 dt; in the step where a contact begins or ends,
    // the share of the step spent overlapping. Zero out of reach. (The energy account
    // adds the work of the same force over the difference between v_n and the velocity
    // velocity Verlet moves the spheres by: engine/run.cpp, dissipation_correction.)
    template <class Ops, class V>
    V dissipation(const Ops& o, V overlap, V normal_velocity) const {
        const V zero = o.set1(0.0);
        const V h = o.mul(o.set1(-0.5 * dt), normal_velocity);
        const V travel = o.sub(o.max(o.add(overlap, h), zero), o.max(o.sub(overlap, h), zero));
        return o.mul(o.set1(-c), o.mul(travel, normal_velocity));
    }
    double dissipation(double overlap, double normal_velocity) const {
        return dissipation(simd::Scalar{}, overlap, normal_velocity);
    }
    // Elastic energy stored in a contact.
    constexpr double elastic_energy(double overlap) const { return 0.5 * k * overlap * overlap; }
};

// Hertzian spring-dashpot with a velocity-independent restitution (Tsuji, Tanaka and
// Ishida 1992), on the same overlap and normal velocity:
//   F_n = k delta^(3/2) - c delta^(1/4) v_n,  c = alpha sqrt(k m_eff),
// k = k_h (force / length^(3/2)), alpha a number that depends on e_n only. With
// x = delta / L and time in T, L = v T, T = (m_eff/k)^(2/5) v^(-1/5) (v the impact speed),
// every collision is the same dimensionless one,
//   x'' = -x^(3/2) - alpha x^(1/4) x',  x(0) = 0, x'(0) = 1,
// so its restitution is e(alpha) whatever the speed, and its duration t_c = T tau_c(alpha)
// (undamped: tau_c = 2 (5/4)^(2/5) Gamma(7/5) sqrt(pi) / Gamma(9/10) = 3.21807, so
// t_c = 3.21807 (m_eff/k)^(2/5) v^(-1/5): faster impacts are shorter). alpha is found
// for the requested e_n by solving that collision numerically (hertz_damping in
// engine/scene.hpp) once per scene; one instance per kind of contact (m_eff = m/2
// between flowing spheres, m against a wall sphere), so every contact has restitution
// e_n. No clipping of the (slightly attractive) force at the end of a contact, as in
// the linear law: the restitution is that of the collision above.
//
// Time discretisation as the linear law's: the spring sampled at the instant, the
// dashpot's impulse over the step [t - dt/2, t + dt/2] taken as the change of
// c G(delta) across it, G(delta) = (4/5) max(0, delta)^(5/4) (so that dG/dt = delta^(1/4)
// d delta/dt), the overlap extrapolated with its rate -v_n:
//   F_dashpot = (c/dt) (G(delta + h) - G(delta - h)),  h = -v_n dt/2.
// Inside a contact this is -c delta^(1/4) v_n to O(dt^2); in the step where a contact
// begins or ends, the part of the impulse that step deserves. Exactly zero out of reach,
// delta <= -|h|, as the linear law (the contact list relies on it).
struct HertzSpringDashpot {
    double k = 0;   // stiffness k_h
    double c = 0;   // dashpot prefactor c_h = alpha sqrt(k_h m_eff)
    double dt = 0;  // time step

    // delta^(5/4) of a non-negative delta.
    template <class Ops, class V>
    static V five_quarters(const Ops& o, V x) { return o.mul(x, o.sqrt(o.sqrt(x))); }

    template <class Ops, class V>
    V normal_force(const Ops& o, V overlap, V normal_velocity) const {
        const V zero = o.set1(0.0);
        const V h = o.mul(o.set1(-0.5 * dt), normal_velocity);
        const V ahead = o.max(o.add(overlap, h), zero), behind = o.max(o.sub(overlap, h), zero);
        const V inside = o.max(overlap, zero);
        const V spring = o.mul(o.set1(k), o.mul(inside, o.sqrt(inside)));
        const V dashpot = o.mul(o.set1(0.8 * c / dt), o.sub(five_quarters(o, ahead), five_quarters(o, behind)));
        return o.add(spring, dashpot);
    }
    // Its two parts (for the energy account; normal_force is written out whole, as the
    // linear law's): the spring's, k max(0, delta)^(3/2), and the dashpot's.
    template <class Ops, class V>
    V spring(const Ops& o, V overlap) const {
        const V inside = o.max(overlap, o.set1(0.0));
        return o.mul(o.set1(k), o.mul(inside, o.sqrt(inside)));
    }
    template <class Ops, class V>
    V dashpot(const Ops& o, V overlap, V normal_velocity) const {
        const V zero = o.set1(0.0);
        const V h = o.mul(o.set1(-0.5 * dt), normal_velocity);
        const V ahead = o.max(o.add(overlap, h), zero), behind = o.max(o.sub(overlap, h), zero);
        return o.mul(o.set1(0.8 * c / dt), o.sub(five_quarters(o, ahead), five_quarters(o, behind)));
    }
    double normal_force(double overlap, double normal_velocity) const {
        return normal_force(simd::Scalar{}, overlap, normal_velocity);
    }
    // The dashpot's force above times the relative normal displacement over the step,
    // -v_n dt: c (G(delta + h) - G(delta - h)) (-v_n); c delta^(1/4) v_n^2 dt inside a contact.
    template <class Ops, class V>
    V dissipation(const Ops& o, V overlap, V normal_velocity) const {
        const V zero = o.set1(0.0);
        const V h = o.mul(o.set1(-0.5 * dt), normal_velocity);
        const V ahead = o.max(o.add(overlap, h), zero), behind = o.max(o.sub(overlap, h), zero);
        const V travel = o.sub(five_quarters(o, ahead), five_quarters(o, behind));
        return o.mul(o.set1(-0.8 * c), o.mul(travel, normal_velocity));
    }
    double dissipation(double overlap, double normal_velocity) const {
        return dissipation(simd::Scalar{}, overlap, normal_velocity);
    }
    // Elastic energy stored in a contact: the integral of k delta^(3/2), 2/5 k delta^(5/2).
    double elastic_energy(double overlap) const { return 0.4 * k * overlap * overlap * std::sqrt(overlap); }
};

}  // namespace vibroshear

namespace vibroshear {

// Cundall-Strack tangential spring with history and a tangential dashpot, capped by
// Coulomb's limit (docs/model.md §2), as LAMMPS's gran/hooke/history:
//   xi <- xi rotated onto the tangent plane (its length kept) + v_t dt,
//   F_t = -k_t xi - c_t v_t;  if |F_t| > mu |F_n|: F_t <- mu |F_n| F_t/|F_t| and
//   xi <- -(F_t + c_t v_t)/k_t (the spring stretched only as far as sliding allows).
// v_t is the tangential relative velocity of the two contact points,
//   v_c = u_i - u_j + n x (R_i w_i + R_j w_j),  v_t = v_c - (v_c . n) n,
// n = (r_i - r_j)/|r_i - r_j|. The dashpot takes it from the predicted full-step
// velocities and spins (as the normal dashpot); the spring's stretch from the half-step
// ones, the velocities of the drift that brought the spheres here: with the full-step
// ones the stretch would lead the motion by half a step, a spurious damping that took
// 5 % off the tangential restitution at dt = t_c/50 (tests/engine/test_friction.cpp). xi is i's displacement relative to j; the force on i is
// F_n n + F_t, the torque on each sphere -R n x F_t. A contact exists while the spheres
// overlap; its xi starts from zero.
struct TangentialSpring {
    double k = 0;   // k_t
    double c = 0;   // c_t
    double mu = 0;  // mu_p
    double dt = 0;

    // Three doubles, for one contact (the scalar pair loop keeps them in registers).
    struct V3 {
        double x, y, z;
        friend V3 operator+(V3 a, V3 b) { return {a.x + b.x, a.y + b.y, a.z + b.z}; }
        friend V3 operator-(V3 a, V3 b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
        friend V3 operator*(double s, V3 a) { return {s * a.x, s * a.y, s * a.z}; }
        friend double dot(V3 a, V3 b) { return (a.x * b.x + a.y * b.y) + a.z * b.z; }
        friend V3 cross(V3 a, V3 b) { return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x}; }
    };
    struct Result {
        V3 force;  // F_t on i
        V3 xi;     // the new history
        double dissipated;  // by the dashpot and sliding over the step: -F_t . v_t dt - (change of 1/2 k_t xi^2)
    };
    // xi: the contact's history (zero for a new contact); n: the unit normal; vc, vc_drift:
    // the contact points' relative velocity, predicted and of the drift; fn: the normal
    // force's magnitude along n; elapsed: the time the contact has moved over since the
    // last step, dt, or for a new contact the time since it began, overlap / |v_n| (at
    // most dt), so that its spring does not start stretched by v_t dt whatever the
    // instant of impact.
    Result evaluate(V3 xi, V3 n, V3 vc, V3 vc_drift, double fn, double elapsed) const {
        const double before = dot(xi, xi);
        const double along = dot(xi, n);
        // Onto the tangent plane, the length kept: |xi - (xi.n) n|^2 = before - along^2, so
        // the factor is (1 - q)^(-1/2), q = along^2/before; q is the square of the normal's
        // turn since the last step (about 1e-8 in the dense flow), where the series to q^2
        // is exact to rounding; a larger turn takes the square root.
        if (along != 0.0) {
            xi = xi - along * n;
            const double q = along * along / before;
            xi = (q < 1e-4 ? 1.0 + q * (0.5 + 0.375 * q) : 1.0 / std::sqrt(1.0 - q)) * xi;
        }
        const V3 vt = vc - dot(vc, n) * n;
        xi = xi + elapsed * (vc_drift - dot(vc_drift, n) * n);
        V3 f = -k * xi - c * vt;
        const double limit = mu * std::abs(fn), f2 = dot(f, f);
        if (f2 > limit * limit) {
            f = (limit / std::sqrt(f2)) * f;
            xi = (-1.0 / k) * (f + c * vt);
        }
        return {f, xi, -dot(f, vt) * dt - 0.5 * k * (dot(xi, xi) - before)};
    }
    double elastic_energy(V3 xi) const { return 0.5 * k * dot(xi, xi); }
};

}  // namespace vibroshear
