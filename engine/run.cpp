// System: the hot loop — run() over the steps, the kick-drift pass,
// the forces through the pair loop, and the dispatch of a scene's effects to the
// instantiation that computes them (engine/effects.hpp). The only file that includes the
// force kernels.
#include "engine/system.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "engine/frictional_avx512.hpp"
#include "engine/pair_loop.hpp"
#include "engine/simd.hpp"

namespace vibroshear {

template <bool Gravity, bool Started, bool Energy, bool Friction, class Law, bool Dispersed>
double System::compute_forces() {
    const int n = n_;
    const auto F = force_slots<Friction>();
    ForceTorque* __restrict FT = force_torque_.data();
    const int nw = lattice_.size();
    const double weight = Gravity ? -scene_.mass * scene_.params.gravity : 0.0;
    if constexpr (!Started) {
        if constexpr (Dispersed)
            for (int i = 0; i < n; ++i) F(i) = Vec4{0.0, 0.0, Gravity ? -mass_[i] * scene_.params.gravity : 0.0, 0.0};
        else
            for (int i = 0; i < n; ++i) F(i) = Vec4{0.0, 0.0, weight, 0.0};
    }
    for (int w = n; w < n + 2 * nw; ++w) F(w) = Vec4{0.0, 0.0, 0.0, 0.0};
    if constexpr (Friction) {
        // The flowing spheres' torque slots were reset by spin_kick (Started).
        for (int w = Started ? n : 0; w < n + 2 * nw; ++w) FT[w].t = Vec4{0.0, 0.0, 0.0, 0.0};
    }
    planes_.place_walls(scene_, step_, n_, rec_.data(), vel_.data(), friction_);
    const double Lx = scene_.Lx, Ly = scene_.Ly;
    // Every entry of the contact list in two segments (engine/pair_loop.hpp), the pairs
    // of flowing spheres [0, wall_begin) and the wall entries after them, each with its
    // law (a wall sphere is infinitely heavy: the dashpot of m_eff = m, not m/2).
    double dissipated = 0.0;  // by the dashpots over the step (Energy only)
    // Energy only: the forces whose work that counts, per record (dissipation_correction
    // reads them and sets them back to zero).
    if constexpr (Energy)
        if (damping_.size() != static_cast<std::size_t>(n + 2 * nw)) damping_.assign(static_cast<std::size_t>(n + 2 * nw), Vec4{});
    Vec4* const D = Energy ? damping_.data() : nullptr;
    // The half-step reach of a force (contact_law.hpp: |h| = dt |v_n| / 2): between two
    // flowing spheres |v_n| <= 2 max|u|, against a wall sphere max|u| + its plane's speed.
    // For the scalar loops (dispersity, friction without AVX-512); the AVX-512 reach pass
    // bounds each entry by its own two records' reach pads instead.
    const double pair_reach = 1.0 + scene_.dt * speed_bound_;
    const double wall_reach = 1.0 + 0.5 * scene_.dt * (speed_bound_ + planes_.speed(scene_, planes_.top_vz_predicted));
    double max_overlap = 0.0;
    const auto [pair_law, wall_law] = laws<Law>();
    if constexpr (Friction) {
        auto segment = [&](const Law law, const TangentialSpring tangential, double reach, std::size_t begin,
                           std::size_t end) {
            if constexpr (Dispersed) {
                return frictional_segment<Energy, Law, true>(law, tangential, contact_, begin, end, reach, rec_.data(),
                                                             spin_.data(), vel_.data(), force_torque_.data(),
                                                             history_.data(), static_cast<double>(step_),
                                                             Lx, Ly, dissipated, D, sizes_);
            } else {
#if defined(__AVX512F__) && defined(__AVX512DQ__) && defined(__AVX512VL__)
                return frictional_segment_avx512<Energy>(law, tangential, contact_, begin, end, rec_.data(),
                                                         spin_.data(), vel_.data(), force_torque_.data(),
                                                         history_.data(), static_cast<double>(step_), Lx,
                                                         Ly, friction_buffers_, dissipated, D);
#else
                return frictional_segment<Energy>(law, tangential, contact_, begin, end, reach, rec_.data(), spin_.data(),
                                                  vel_.data(), force_torque_.data(),
                                                  history_.data(), static_cast<double>(step_), Lx, Ly, dissipated, D);
#endif
            }
        };
        const double pairs = segment(pair_law, pair_tangential_, pair_reach, 0, contact_.wall_begin);
        max_overlap = std::max(pairs, segment(wall_law, wall_tangential_, wall_reach, contact_.wall_begin, contact_.size));
    } else {
        auto segment = [&](const Law law, double reach, std::size_t begin, std::size_t end) {
            if constexpr (Dispersed)
                return dispersed_segment<Energy>(law, sizes_, contact_, begin, end, reach, rec_.data(), force_.data(), Lx, Ly,
                                                 dissipated, D);
            else
                return pair_segment<Energy>(law, contact_, begin, end, rec_.data(), force_.data(), buffers_, Lx, Ly, dissipated, D);
        };
        max_overlap = std::max(segment(pair_law, pair_reach, 0, contact_.wall_begin),
                               segment(wall_law, wall_reach, contact_.wall_begin, contact_.size));
    }

    // The grains' forces on the planes: the sums over their wall spheres' slots.
    Vec4 bottom = {0.0, 0.0, 0.0, 0.0}, top = {0.0, 0.0, 0.0, 0.0};
    for (int w = 0; w < nw; ++w) {
        bottom += F(n + w);
        top += F(n + nw + w);
    }
    Fz_bottom_ = bottom[2];
    Fx_top_ = top[0];
    Fz_top_ = top[2];
    max_overlap_ = max_overlap;
    return dissipated;
}

// The dissipation compute_forces returns is, for each dashpot force (and with friction
// each tangential force and its torques), the force times the relative displacement
// over the step that the dashpot velocities predict, -u dt, u = v(t - dt/2) + dt/2
// F(t - dt)/m. Velocity Verlet applies the force of step t over [t - dt/2, t + dt/2],
// over which it moves every sphere by v(t) dt, v(t) = v(t - dt/2) + dt/2 F(t)/m (the
// velocity its kinetic energy sees). The difference is O(dt^2) of the dissipation (about
// 1 % at dt = t_c/20 on the study's scene) and always of one sign, so the account would
// not close without it:
//   -dt sum_r G_r . (v_r - u_r)  -  dt sum_i T_i . (w_i - w_pred,i)
// over the records r (flowing spheres and both planes' wall spheres), G_r the forces on
// r whose work the dissipation counts (damping_, which the force kernels sum: the normal
// dashpots' and the tangential forces); T_i the torque on sphere i, w_i its spin at t
// and w_pred,i the predicted spin the tangential dashpots used. The vibrating plane's v
// is its mean velocity over the step around t, the shearing plane's its z velocity at t;
// its x motion is exact. With friction, also the energy of the tangential springs of the
// contacts that ended at this step, which no longer count in the elastic energy.
template <bool Gravity, bool Friction, bool Dispersed>
double System::dissipation_correction(double half_inv_M, double plane_weight) {
    const int n = n_, nw = lattice_.size();
    Vec4* __restrict G = damping_.data();
    const auto F = force_slots<Friction>();
    const double dt = scene_.dt, h = 0.5 * dt / scene_.mass;
    const Vec4 zero = {0.0, 0.0, 0.0, 0.0};
    auto dot3 = [](const Vec4& a, const Vec4& b) { return (a[0] * b[0] + a[1] * b[1]) + a[2] * b[2]; };
    double sum = 0.0;
    for (int i = 0; i < n; ++i) {
        const double hi = Dispersed ? half_kick_[i] : h;
        sum += dot3(G[i], (vel_[i] + hi * F(i)) - rec_[i].u);
        G[i] = zero;
        if constexpr (Friction) {
            const double hs = Dispersed ? half_spin_kick_[i] : 0.5 * dt / scene_.inertia;
            const Vec4& t = force_torque_[i].t;
            sum += dot3(t, (spin_[i].drift + hs * t) - spin_[i].predicted);
        }
    }
    // The planes' wall spheres move as their plane: only z differs from the dashpot velocity.
    double bottom = 0.0, top = 0.0;
    for (int w = 0; w < nw; ++w) {
        bottom += G[n + w][2];
        top += G[n + nw + w][2];
        G[n + w] = zero;
        G[n + nw + w] = zero;
    }
    if (scene_.omega > 0.0) {
        const double t = static_cast<double>(step_) * dt;
        const double mean = scene_.vibration_mean_vz(t, dt);
        sum += bottom * (mean - planes_.bottom_vz);
    }
    if (!top_fixed_) {
        const double v = planes_.top_vz + half_inv_M * ((Fz_top_ - scene_.load) - plane_weight);
        sum += top * (v - planes_.top_vz_predicted);
    }
    double ended = 0.0;
    if constexpr (Friction) {
        // A contact that ended at this step (its history updated at the step before, not
        // at this one) takes its tangential spring's energy with it.
        const double previous = static_cast<double>(step_) - 1.0;
        for (const Vec4& xi : history_)
            if (xi[3] == previous) ended += pair_tangential_.elastic_energy({xi[0], xi[1], xi[2]});
    }
    return ended - dt * sum;
}

// Velocity Verlet. The second half kick of one step and the first of the next use the
// same force and follow each other, so they run in one pass over the spheres together
// with the drift (Kicks = 2; Kicks = 1 starts a run). With the drift come the dashpot
// velocity, the predicted full-step velocity v(t + dt) ~ v(t + dt/2) + dt/2 F(t)/m, and
// the two maxima the list checks need (returned: squared displacement since the
// contact list's build, squared dashpot speed). Spins (friction): also the spins' half
// kicks, the predicted spins and the torques' reset, as spin_kick (in the same pass,
// which saves a pass over the records).
template <int Kicks, bool Gravity, bool Dispersed, bool Spins>
System::Drift System::kick_drift() {
    const double dt = scene_.dt, h = 0.5 * dt / scene_.mass;
    [[maybe_unused]] const double h_spin = Spins ? 0.5 * scene_.dt / scene_.inertia : 0.0;
    // The force slots, once read, start the next force sum (the weight, or zero).
    const Vec4 start = {0.0, 0.0, Gravity ? -scene_.mass * scene_.params.gravity : 0.0, 0.0};
    PairRecord* __restrict rec = rec_.data();
    Vec4* __restrict vel = vel_.data();
    const auto F = force_slots<Spins>();
    const Vec4* __restrict ref = cref_.data();
    // One sphere: returns its squared displacement since the contact list's build and
    // its squared dashpot speed, as x y z 0 vectors of squares. Its position is stored
    // as x y z 0; the caller writes the reach pad.
    // (With dispersity each sphere's own dt/(2 m_i) and weight.)
    auto sphere = [&](int i, Vec4& e2, Vec4& u2) __attribute__((always_inline)) {
        const Vec4 f = F(i);
        double hi = h;
        if constexpr (Dispersed) {
            hi = half_kick_[i];
            F(i) = Vec4{0.0, 0.0, Gravity ? -mass_[i] * scene_.params.gravity : 0.0, 0.0};
        } else {
            F(i) = start;
        }
        Vec4 v = vel[i] + hi * f;
        if constexpr (Kicks == 2) v += hi * f;
        const Vec4 u = v + hi * f;
        Vec4 r = rec[i].r + dt * v;
        // x y z 0 for the displacement (the caller writes the reach pad).
#if defined(__AVX2__)
        r = _mm256_blend_pd(r, _mm256_setzero_pd(), 0x8);  // (r[3] = 0 compiles to three shuffles)
#else
        r[3] = 0.0;
#endif
        vel[i] = v;
        rec[i].r = r;
        rec[i].u = u;
        const Vec4 e = r - ref[i];
        e2 = e * e;
        u2 = u * u;
        if constexpr (Spins) spin_kick_one<Kicks, Dispersed>(i, h_spin);
    };
    double max_c2 = 0.0, max_u2 = 0.0;
    int i = 0;
#if defined(__AVX2__)
    // Four spheres at a time, so that the sums of squares are added across in a few
    // shuffles (the pad lanes are zero: x^2 + y^2 + (z^2 + 0) as one sphere alone).
    auto sums4 = [](Vec4 a, Vec4 b, Vec4 c, Vec4 d) __attribute__((always_inline)) {
        const __m256d ab = _mm256_hadd_pd(a, b), cd = _mm256_hadd_pd(c, d);  // a0+a1 b0+b1 a2+a3 b2+b3 ...
        return _mm256_add_pd(_mm256_permute2f128_pd(ab, cd, 0x20), _mm256_permute2f128_pd(ab, cd, 0x31));
    };
    __m256d mc = _mm256_setzero_pd(), mu = _mm256_setzero_pd();
    for (; i + 4 <= n_; i += 4) {
        Vec4 e0, e1, e2, e3, u0, u1, u2, u3;
        sphere(i, e0, u0);
        sphere(i + 1, e1, u1);
        sphere(i + 2, e2, u2);
        sphere(i + 3, e3, u3);
        mc = _mm256_max_pd(mc, sums4(e0, e1, e2, e3));
        const __m256d speed2 = sums4(u0, u1, u2, u3);
        mu = _mm256_max_pd(mu, speed2);
#if defined(__AVX512F__) && defined(__AVX512VL__)
        // The four reach pads (read by the AVX-512 reach pass only), dt |u| / 2 from an
        // estimate of 1/|u| good to 2^-14, made an upper bound by 2^-12 more: a bound is
        // all the pass needs (a NaN or infinite speed gives a NaN pad: its entries are kept).
        const __m256d floor = _mm256_set1_pd(std::numeric_limits<double>::min());
        const __m256d speed = _mm256_mul_pd(speed2, _mm256_rsqrt14_pd(_mm256_max_pd(speed2, floor)));
        const __m256d pads = _mm256_mul_pd(_mm256_set1_pd(0.5 * dt * (1.0 + 0x1p-12)), speed);
        // Into the positions' fourth lanes, by stores of 64-bit halves (one shuffle).
        const __m128d low = _mm256_castpd256_pd128(pads), high = _mm256_extractf128_pd(pads, 1);
        _mm_storel_pd(&rec[i].r[3], low);
        _mm_storeh_pd(&rec[i + 1].r[3], low);
        _mm_storel_pd(&rec[i + 2].r[3], high);
        _mm_storeh_pd(&rec[i + 3].r[3], high);
#endif
    }
    alignas(32) double lanes[8];
    _mm256_store_pd(lanes, mc);
    _mm256_store_pd(lanes + 4, mu);
    for (int q = 0; q < 4; ++q) {
        max_c2 = std::max(max_c2, lanes[q]);
        max_u2 = std::max(max_u2, lanes[4 + q]);
    }
#endif
    for (; i < n_; ++i) {
        Vec4 e2, u2;
        sphere(i, e2, u2);
        max_c2 = std::max(max_c2, (e2[0] + e2[1]) + e2[2]);
        max_u2 = std::max(max_u2, (u2[0] + u2[1]) + u2[2]);
        rec[i].r[3] = reach_pad(&rec[i].u[0], dt);
    }
    return {max_c2, max_u2};
}

template <bool Dispersed>
void System::kick() {
    const double h = 0.5 * scene_.dt / scene_.mass;
    Vec4* __restrict vel = vel_.data();
    if constexpr (Dispersed)
        for (int i = 0; i < n_; ++i) vel[i] += half_kick_[i] * force_of(i);
    else
        for (int i = 0; i < n_; ++i) vel[i] += h * force_of(i);
}

template <int Kicks, bool Dispersed>
void System::spin_kick_one(int i, double h0) {
    Spin* __restrict spin = spin_.data();
    ForceTorque* __restrict ft = force_torque_.data();
    const Vec4 t = ft[i].t;
    double h = h0;
    if constexpr (Dispersed) h = half_spin_kick_[i];
    Vec4 w = spin[i].drift + h * t;
    if constexpr (Kicks == 0) {
        spin[i].drift = w;  // the last half kick of a run: the torque stays for the next run's first
        return;
    }
    if constexpr (Kicks == 2) w += h * t;
    spin[i].drift = w;
    spin[i].predicted = w + h * t;
    ft[i].t = Vec4{0.0, 0.0, 0.0, 0.0};
}

template <int Kicks, bool Dispersed>
void System::spin_kick() {
    const double h0 = 0.5 * scene_.dt / scene_.inertia;
    for (int i = 0; i < n_; ++i) spin_kick_one<Kicks, Dispersed>(i, h0);
}

template <bool Gravity, bool Energy, bool Friction, class Law, bool Dispersed>
void System::run(std::int64_t steps, StepSums& sums) {
    if (steps <= 0) return;
    const double dt = scene_.dt;
    const double plane_weight = Gravity ? scene_.plane_mass * scene_.params.gravity : 0.0;
    const double half_inv_M = 0.5 * dt / scene_.plane_mass;
    // The energy account (EnergyAccount): each step's works from the forces at its two
    // ends; gravity's from the displacement of the centre of mass over the whole run.
    EnergyAccount acc;
    double sum_z_before = 0.0, top_z_before = 0.0;
    double Fz_bottom_before = 0.0, Fx_top_before = 0.0, bottom_z_before = 0.0, top_z_step = 0.0;
    if constexpr (Energy) {
        if constexpr (Gravity)
            for (int i = 0; i < n_; ++i) sum_z_before += Dispersed ? mass_[i] * z_[i] : z_[i];
        top_z_before = planes_.top_z;
        Fz_bottom_before = Fz_bottom_;
        Fx_top_before = Fx_top_;
        bottom_z_before = planes_.bottom_z;
        top_z_step = planes_.top_z;
    }
    Drift drift = kick_drift<1, Gravity, Dispersed, Friction>();
    for (std::int64_t s = 0; s < steps; ++s) {
        // The particles have been kicked and drifted to t + dt; now the planes.
        if (!top_fixed_) planes_.kick_drift<Gravity>(scene_, Fz_top_, half_inv_M, plane_weight);
        ++step_;
        planes_.move_to(scene_, step_);
        speed_bound_ = std::sqrt(drift.max_u2);
        // A sphere's displacement since the Verlet build is at most its displacement since
        // the contact list's build plus the distance between the two references.
        const double moved = std::sqrt(drift.max_c2);
        if (lists_stale(moved + contact_offset_)) {
            unpack_state();
            rebuild_neighbours();  // and the contact list
        } else if (2.0 * moved + dt * speed_bound_ >= contact_.margin) {
            build_contacts();
        }
        double dissipated = compute_forces<Gravity, true, Energy, Friction, Law, Dispersed>();
        if constexpr (Energy) dissipated += dissipation_correction<Gravity, Friction, Dispersed>(half_inv_M, plane_weight);
        if (!top_fixed_) planes_.kick<Gravity>(scene_, Fz_top_, half_inv_M, plane_weight);

        sums.steps += 1;
        sums.H += planes_.top_z - planes_.bottom_z;
        sums.Fx_top += Fx_top_;
        sums.Fz_top += Fz_top_;
        sums.Fz_bottom += Fz_bottom_;
        sums.power += -Fz_bottom_ * planes_.bottom_vz;
        sums.max_overlap = std::max(sums.max_overlap, max_overlap_);
        if constexpr (Energy) {
            acc.steps += 1;
            acc.dissipated += dissipated;
            acc.work_bottom -= 0.5 * (Fz_bottom_before + Fz_bottom_) * (planes_.bottom_z - bottom_z_before);
            acc.work_shear -= 0.5 * (Fx_top_before + Fx_top_) * (scene_.params.shear_speed * dt);
            acc.work_load -= scene_.load * (planes_.top_z - top_z_step);
            Fz_bottom_before = Fz_bottom_;
            Fx_top_before = Fx_top_;
            bottom_z_before = planes_.bottom_z;
            top_z_step = planes_.top_z;
        } else {
            (void)dissipated;
        }
        if (s + 1 < steps) {
            drift = kick_drift<2, Gravity, Dispersed, Friction>();  // the end of this step and the start of the next
        } else {
            kick<Dispersed>();
            if constexpr (Friction) spin_kick<0, Dispersed>();
        }
    }
    unpack_state();
    if constexpr (Energy) {
        if constexpr (Gravity) {
            double sum_z = 0.0;
            for (int i = 0; i < n_; ++i) sum_z += Dispersed ? mass_[i] * z_[i] : z_[i];
            // (With dispersity the sums are of m_i z_i, the mass already in them.)
            acc.work_gravity = -(Dispersed ? 1.0 : scene_.mass) * scene_.params.gravity * (sum_z - sum_z_before) -
                               plane_weight * (planes_.top_z - top_z_before);
        }
        energy_.steps += acc.steps;
        energy_.dissipated += acc.dissipated;
        energy_.work_bottom += acc.work_bottom;
        energy_.work_shear += acc.work_shear;
        energy_.work_load += acc.work_load;
        energy_.work_gravity += acc.work_gravity;
    }
}

// The effects a scene calls for are chosen here, once per call (engine/effects.hpp), not
// per step or contact.
void System::advance(std::int64_t steps, StepSums& sums) {
    with_effects(effects(energy_on_), [&]<class E>(E) {
        run<E::gravity, E::energy, E::friction, typename E::Law, E::dispersed>(steps, sums);
    });
}

void System::advance(std::int64_t steps) {
    StepSums sums;
    advance(steps, sums);
}

// The forces from scratch (no start value in the slots), for the scene's effects, without
// the energy account (the start-up's F(0)).
void System::compute_forces_now() {
    with_effects(effects(false), [&]<class E>(E) {
        compute_forces<E::gravity, false, false, E::friction, typename E::Law, E::dispersed>();
    });
}

}  // namespace vibroshear
