// The frictional pair loop with AVX-512: the same law as frictional_segment
// (engine/pair_loop.hpp: a normal law and a TangentialSpring, per-contact history,
// torques), eight entries at a time, in chunks of the contact list through four passes:
//  - reach: the entries within the half-step reach of a force (reach_pass), with their
//    position differences and the Verlet entry of their history;
//  - normal: the geometry and normal law of each, the touching entries packed for the
//    tangential pass, the places of those with a force listed for the Newton pass (the
//    force itself kept here only for the rare ones that do not touch);
//  - tangential: eight touching entries at a time, the branches of the scalar law as
//    masks (a new contact, a sliding one); the histories, spins and drift velocities of
//    both ends turned into x, y, z registers by transposes (no gathers), the histories
//    written back whole; the force completed in the entry's place, and the torque (in
//    four loops over the chunk's touching entries: the histories turned; the contact
//    velocities and the stretch; the spring, its cut and the history; force and torque);
//  - Newton: each listed entry's force and torque added to both ends' ForceTorque lines
//    in list order (two 256-bit read-modify-writes on one line per end).
// Used when the processor has AVX-512 (System::compute_forces); otherwise
// frictional_segment, one entry at a time. The two agree to rounding (the sums run in
// another order and the tangent-plane rescaling is the exact square root here, its
// series there), not bit for bit: results are reproducible on one build.
#pragma once

#if defined(__AVX512F__) && defined(__AVX512DQ__) && defined(__AVX512VL__)

#include <algorithm>
#include <cstdint>
#include <vector>

#include "engine/contact_law.hpp"
#include "engine/contact_list.hpp"
#include "engine/kernel_buffers.hpp"
#include "engine/pair_loop.hpp"
#include "engine/records.hpp"
#include "engine/simd.hpp"

namespace vibroshear {

// The entries [begin, end) of `contacts`, as frictional_segment (the wall spheres' torques
// are summed too, and not used: they do not turn).
template <bool Energy, class Law>
double frictional_segment_avx512(const Law law, const TangentialSpring tangential, const ContactList& contacts,
                                 std::size_t begin, std::size_t end, const PairRecord* records,
                                 const Spin* spins, const Vec4* drift, ForceTorque* sums,
                                 Vec4* history, double step, double Lx, double Ly, FrictionBuffers& buf,
                                 double& dissipated, Vec4* dashpots) {
    if constexpr (Energy) buf.keep_damping();
    using V = __m512d;
    const simd::Avx512 o;
    const PairRecord* __restrict P = records;
    double* __restrict Ax = buf.dx.data();
    double* __restrict Ay = buf.dy.data();
    double* __restrict Az = buf.dz.data();
    std::uint32_t* __restrict Ai = buf.i.data();
    std::uint32_t* __restrict Aj = buf.j.data();
    std::uint32_t* __restrict As = buf.src.data();
    ForceTorque* __restrict Ek = buf.sums.data();
    double* __restrict Nx = buf.normal_array(0);
    double* __restrict Ny = buf.normal_array(1);
    double* __restrict Nz = buf.normal_array(2);
    double* __restrict Ux = buf.normal_array(3);
    double* __restrict Uy = buf.normal_array(4);
    double* __restrict Uz = buf.normal_array(5);
    double* __restrict Fn = buf.normal_array(6);
    double* __restrict Sp = Energy ? buf.springs[0].v : nullptr;
    Vec4* __restrict Dk = Energy ? buf.damping.data() : nullptr;
    std::uint32_t* __restrict Ti = buf.ti.data();
    std::uint32_t* __restrict Tj = buf.tj.data();
    std::uint32_t* __restrict Ts = buf.ts.data();
    std::uint32_t* __restrict Tp = buf.tp.data();
    std::uint32_t* __restrict Ac = buf.acting.data();
    double* __restrict Sx = buf.stretch_array(0);
    double* __restrict Sy = buf.stretch_array(1);
    double* __restrict Sz = buf.stretch_array(2);
    double* __restrict Wx = buf.stretch_array(3);
    double* __restrict Wy = buf.stretch_array(4);
    double* __restrict Wz = buf.stretch_array(5);
    double* __restrict Sb = buf.stretch_array(6);
    std::uint8_t* __restrict Lm = buf.live.data();
    auto rec_at = [P](std::uint32_t off) { return record_at(P, off); };
    const V zero = o.set1(0.0), half = o.set1(0.5);
    const V k_t = o.set1(tangential.k), c_t = o.set1(tangential.c), mu = o.set1(tangential.mu), dt = o.set1(tangential.dt);
    const V inv_k = o.set1(-1.0 / tangential.k), previous = o.set1(step - 1.0), one = o.set1(1.0);
    V zmax = zero, zdiss = zero;
    auto dot = [&o](V ax, V ay, V az, V bx, V by, V bz) __attribute__((always_inline)) {
        return o.add(o.add(o.mul(ax, bx), o.mul(ay, by)), o.mul(az, bz));
    };
    // A component of a cross product: a d - b c ((n x w)_x = crossc(n_y, n_z, w_y, w_z)).
    auto crossc = [&o](V a, V b, V c, V d) __attribute__((always_inline)) { return o.sub(o.mul(a, d), o.mul(b, c)); };
    // The overlap 1 - r and 1/r of position differences: the normal pass's, and in the
    // second loop a new contact's again (the same operations; the compiler may fuse
    // them differently in the two places, so the last bit may differ: results stay a
    // fixed function of the state on one build).
    auto overlap_of = [&](V dx, V dy, V dz, V& inv_r) __attribute__((always_inline)) {
        const V r2 = dot(dx, dy, dz, dx, dy, dz);
        inv_r = o.rsqrt(r2);
        return o.sub(one, o.mul(r2, inv_r));
    };
    // The lanes of the register at q that hold the first `count` entries of a packed
    // buffer (all eight but in its last register; q < count).
    auto lanes_below = [](std::size_t count, std::size_t q) {
        return count - q >= 8 ? __mmask8{0xFF} : static_cast<__mmask8>((1u << (count - q)) - 1u);
    };
    for (std::size_t b = begin; b < end; b += FrictionBuffers::chunk) {
        const std::size_t e = std::min(end, b + FrictionBuffers::chunk);
        std::size_t listed = 0;  // in reach (m: padded to whole registers)
        const std::size_t m = reach_pass<true>(contacts, b, e, P, Lx, Ly, Ax, Ay, Az, Ai, Aj, As, &listed);
        // Normal pass: the geometry and the normal law of every entry in reach; the
        // touching entries' geometry packed for the tangential pass, so that its
        // registers are full of contacts (in the dense state 72 % of the entries in reach
        // touch, and only 11 % of the registers of eight would be full).
        std::size_t c = 0;  // touching entries
        std::size_t a = 0;  // entries with a force
        for (std::size_t q = 0; q < m; q += 8) {
            const V dx = _mm512_loadu_pd(Ax + q), dy = _mm512_loadu_pd(Ay + q), dz = _mm512_loadu_pd(Az + q);
            V ux, uy, uz;
            {
                __m256d d[8];
                for (int t = 0; t < 8; ++t) d[t] = _mm256_sub_pd(_mm256_load_pd(rec_at(Ai[q + t]) + 4), _mm256_load_pd(rec_at(Aj[q + t]) + 4));
                transpose8(d, ux, uy, uz);
            }
            V inv_r;
            const V overlap = overlap_of(dx, dy, dz, inv_r);
            const V nx = o.mul(dx, inv_r), ny = o.mul(dy, inv_r), nz = o.mul(dz, inv_r);
            const V vn = dot(ux, uy, uz, nx, ny, nz);
            const V fn = law.normal_force(o, overlap, vn);
            zmax = o.max(zmax, overlap);
            if constexpr (Energy) zdiss = o.add(zdiss, law.dissipation(o, overlap, vn));
            const __mmask8 touching = _mm512_cmp_pd_mask(overlap, zero, _CMP_GT_OQ);
            // Packed by packed_lanes' permutes (engine/records.hpp); the lanes past the
            // touching ones are written over later.
            const PackedLanes lanes = packed_lanes(touching);
            auto pack = [&](double* to, V v) __attribute__((always_inline)) { _mm512_storeu_pd(to + c, lanes(v)); };
            pack(Nx, nx); pack(Ny, ny); pack(Nz, nz);
            pack(Ux, ux); pack(Uy, uy); pack(Uz, uz);
            pack(Fn, fn);
            if constexpr (Energy) pack(Sp, law.spring(o, simd::opaque(overlap)));
            auto pack_index = [&](std::uint32_t* to, __m256i v) __attribute__((always_inline)) {
                _mm256_storeu_si256(reinterpret_cast<__m256i*>(to + c), lanes(v));
            };
            auto indices = [&](const std::uint32_t* from) { return _mm256_loadu_si256(reinterpret_cast<const __m256i*>(from + q)); };
            pack_index(Ti, indices(Ai)); pack_index(Tj, indices(Aj)); pack_index(Ts, indices(As));
            const __m256i places = _mm256_add_epi32(_mm256_set1_epi32(static_cast<int>(q)), _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7));
            pack_index(Tp, places);
            c += static_cast<std::size_t>(__builtin_popcount(touching));
            // The entries the Newton pass adds up: those with a normal force (a NaN
            // included, to be seen) and the touching ones. The others, in reach but out
            // of their dashpot's reach too, would add exact zeros (a quarter of the
            // entries in reach on the frictional dense state). The padding is left out
            // (q < listed: m is listed rounded up to whole registers).
            const __mmask8 acting =
                static_cast<__mmask8>((_mm512_cmp_pd_mask(fn, zero, _CMP_NEQ_UQ) | touching) & lanes_below(listed, q));
            _mm256_storeu_si256(reinterpret_cast<__m256i*>(Ac + a), _mm256_maskz_compress_epi32(acting, places));
            a += static_cast<std::size_t>(__builtin_popcount(acting));
            // The touching entries' forces and torques are stored by the tangential pass;
            // the normal pass stores (F, 0) only of a register with an entry that has a
            // force but does not touch (a dashpot's force in the step before a contact:
            // 0.4 % of the entries in reach on the frictional dense state; storing every
            // entry's would cost about 9 % of this loop).
            if (acting & ~touching) [[unlikely]] {
                // v[k] holds entries 2k and 2k + 1 in its halves.
                __m512d v[4];
                untranspose8(o.mul(fn, nx), o.mul(fn, ny), o.mul(fn, nz), zero, v);
                for (int k = 0; k < 4; ++k) {
                    _mm512_store_pd(reinterpret_cast<double*>(Ek + q + 2 * k), _mm512_maskz_mov_pd(0x0F, v[k]));
                    _mm512_store_pd(reinterpret_cast<double*>(Ek + q + 2 * k + 1), _mm512_maskz_shuffle_f64x2(0x0F, v[k], v[k], 0x0E));
                    if constexpr (Energy) {  // no spring out of contact: all of it the dashpot's
                        _mm256_store_pd(&Dk[q + 2 * k][0], _mm512_castpd512_pd256(v[k]));
                        _mm256_store_pd(&Dk[q + 2 * k + 1][0], _mm512_extractf64x4_pd(v[k], 1));
                    }
                }
            }
        }
        // The last register's padding: apart, at rest, masked out of the law below; its
        // force and torque go to the place after the padded entries in reach (not added
        // up), its history is slot 0's written back (see below).
        for (std::size_t t = c; t % 8 != 0; ++t) {
            Nx[t] = 1.0; Ny[t] = 0.0; Nz[t] = 0.0; Ux[t] = 0.0; Uy[t] = 0.0; Uz[t] = 0.0;
            Fn[t] = 0.0;
            if constexpr (Energy) Sp[t] = 0.0;
            Ti[t] = 0; Tj[t] = 0; Ts[t] = 0; Tp[t] = static_cast<std::uint32_t>(m);
        }
        // Tangential pass, on the touching entries, in four loops, each short enough
        // (80 to 220 instructions a register) for the out-of-order core to overlap
        // consecutive registers' chains; one loop of all four (450 instructions, about
        // its reorder window's size) makes the frictional step about 4 % slower on the
        // dense state.
        // The lanes of the register at q that hold touching entries (all but in the last).
        auto touching_at = [&lanes_below, c](std::size_t q) { return lanes_below(c, q); };
        // The histories of the register at q (x y z and the step of the last update),
        // transposed (eight scalar loads each through the stack cost a failed
        // store-to-load forwarding per register).
        auto histories_at = [&](std::size_t q, V& hx, V& hy, V& hz, V& hs) __attribute__((always_inline)) {
            __m256d d[8];
            for (int t = 0; t < 8; ++t) d[t] = _mm256_load_pd(reinterpret_cast<const double*>(history + Ts[q + t]));
            transpose8(d, hx, hy, hz, hs);
        };
        // First: the histories, turned onto the tangent plane.
        for (std::size_t q = 0; q < c; q += 8) {
            const __mmask8 touching = touching_at(q);
            const V nx = _mm512_load_pd(Nx + q), ny = _mm512_load_pd(Ny + q), nz = _mm512_load_pd(Nz + q);
            V hx, hy, hz, hs;
            histories_at(q, hx, hy, hz, hs);
            const __mmask8 live = _mm512_cmp_pd_mask(hs, previous, _CMP_EQ_OQ) & touching;
            V xx = _mm512_maskz_mov_pd(live, hx), xy = _mm512_maskz_mov_pd(live, hy), xz = _mm512_maskz_mov_pd(live, hz);
            // Onto the tangent plane, the length kept.
            const V before = dot(xx, xy, xz, xx, xy, xz);
            const V along = dot(xx, xy, xz, nx, ny, nz);
            xx = o.fnmadd(along, nx, xx);
            xy = o.fnmadd(along, ny, xy);
            xz = o.fnmadd(along, nz, xz);
            const V after = dot(xx, xy, xz, xx, xy, xz);
            // sqrt(before / after) as before / sqrt(before after), with one refined
            // reciprocal square root (no divider on the chain to the force). Where the
            // product is not positive (not stretched, nothing left on the plane, or an
            // underflow of two lengths below 1e-77) the stretch is left as it is.
            const V product = o.mul(before, after);
            const __mmask8 rescale = _mm512_cmp_pd_mask(product, zero, _CMP_GT_OQ);
            const V scale = _mm512_mask_mov_pd(one, rescale, o.mul(before, o.rsqrt(product)));
            _mm512_store_pd(Sx + q, o.mul(xx, scale));
            _mm512_store_pd(Sy + q, o.mul(xy, scale));
            _mm512_store_pd(Sz + q, o.mul(xz, scale));
            if constexpr (Energy) _mm512_store_pd(Sb + q, before);
            Lm[q / 8] = live;
        }
        // Second: the contact points' tangential velocities, and the stretch over the step.
        for (std::size_t q = 0; q < c; q += 8) {
            const __mmask8 touching = touching_at(q);
            const V nx = _mm512_load_pd(Nx + q), ny = _mm512_load_pd(Ny + q), nz = _mm512_load_pd(Nz + q);
            const V ux = _mm512_load_pd(Ux + q), uy = _mm512_load_pd(Uy + q), uz = _mm512_load_pd(Uz + q);
            const V vn = dot(ux, uy, uz, nx, ny, nz);  // as the normal pass (to its last bit or so)
            const __mmask8 live = Lm[q / 8];
            // Contact points' relative velocity, predicted (dashpot) and of the drift (stretch).
            // (The spins of each end read as one line, their two sums in one add.)
            V wx, wy, wz, dux, duy, duz, dwx, dwy, dwz;
            {
                __m512d w[8];
                __m256d du[8];
                for (int t = 0; t < 8; ++t) {
                    const std::uint32_t oi = Ti[q + t], oj = Tj[q + t];
                    auto at = [](const Vec4* slots, std::uint32_t off) __attribute__((always_inline)) {
                        return _mm256_load_pd(reinterpret_cast<const double*>(slot_at(slots, off)));
                    };
                    auto line = [](const Spin* slots, std::uint32_t off) __attribute__((always_inline)) {
                        return _mm512_load_pd(reinterpret_cast<const double*>(slot_at(slots, off)));
                    };
                    w[t] = _mm512_add_pd(line(spins, oi), line(spins, oj));
                    du[t] = _mm256_sub_pd(at(drift, oi), at(drift, oj));
                }
                transpose8_pairs(w, wx, wy, wz, dwx, dwy, dwz);
                transpose8(du, dux, duy, duz);
            }
            // v_c = u + n x (w_i + w_j) / 2, the halving after the cross product (a power
            // of two: the same roundings, six multiplications fewer).
            V cx = o.fmadd(half, crossc(ny, nz, wy, wz), ux), cy = o.fmadd(half, crossc(nz, nx, wz, wx), uy),
              cz = o.fmadd(half, crossc(nx, ny, wx, wy), uz);
            V ex = o.fmadd(half, crossc(ny, nz, dwy, dwz), dux), ey = o.fmadd(half, crossc(nz, nx, dwz, dwx), duy),
              ez = o.fmadd(half, crossc(nx, ny, dwx, dwy), duz);
            const V cn = dot(cx, cy, cz, nx, ny, nz), en = dot(ex, ey, ez, nx, ny, nz);
            _mm512_store_pd(Wx + q, o.fnmadd(cn, nx, cx));
            _mm512_store_pd(Wy + q, o.fnmadd(cn, ny, cy));
            _mm512_store_pd(Wz + q, o.fnmadd(cn, nz, cz));
            // A new contact moved since it began (overlap / |v_n|, at most dt); a live one dt.
            const __mmask8 approaching = _mm512_cmp_pd_mask(vn, zero, _CMP_LT_OQ);
            const __mmask8 fresh = static_cast<__mmask8>(~live & approaching & touching);
            V elapsed = dt;
            if (fresh) {
                // The overlap of the new contacts, from their position differences in reach
                // (at their places there).
                const __m256i at = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(Tp + q));
                const V gx = _mm512_mask_i32gather_pd(zero, fresh, at, Ax, 8), gy = _mm512_mask_i32gather_pd(zero, fresh, at, Ay, 8),
                        gz = _mm512_mask_i32gather_pd(zero, fresh, at, Az, 8);
                V inv_r;
                const V overlap = overlap_of(gx, gy, gz, inv_r);
                elapsed = _mm512_mask_mov_pd(dt, fresh, _mm512_min_pd(dt, _mm512_div_pd(overlap, _mm512_sub_pd(zero, vn))));
            }
            _mm512_store_pd(Sx + q, o.fmadd(elapsed, o.fnmadd(en, nx, ex), _mm512_load_pd(Sx + q)));
            _mm512_store_pd(Sy + q, o.fmadd(elapsed, o.fnmadd(en, ny, ey), _mm512_load_pd(Sy + q)));
            _mm512_store_pd(Sz + q, o.fmadd(elapsed, o.fnmadd(en, nz, ez), _mm512_load_pd(Sz + q)));
        }
        // Third: the spring and its Coulomb cut, and the new history; the tangential
        // force kept (in the stretch's place) for the fourth.
        for (std::size_t q = 0; q < c; q += 8) {
            const __mmask8 touching = touching_at(q);
            const V fn = _mm512_load_pd(Fn + q);
            V xx = _mm512_load_pd(Sx + q), xy = _mm512_load_pd(Sy + q), xz = _mm512_load_pd(Sz + q);
            const V vtx = _mm512_load_pd(Wx + q), vty = _mm512_load_pd(Wy + q), vtz = _mm512_load_pd(Wz + q);
            // F_t = -k xi - c v_t, capped at mu |F_n|.
            V gx = o.fnmadd(k_t, xx, o.mul(o.sub(zero, c_t), vtx)), gy = o.fnmadd(k_t, xy, o.mul(o.sub(zero, c_t), vty)),
              gz = o.fnmadd(k_t, xz, o.mul(o.sub(zero, c_t), vtz));
            const V limit = o.mul(mu, _mm512_abs_pd(fn));
            const V f2 = dot(gx, gy, gz, gx, gy, gz);
            const __mmask8 sliding = _mm512_cmp_pd_mask(f2, o.mul(limit, limit), _CMP_GT_OQ) & touching;
            if (sliding) {
                const V cut = o.mul(limit, o.rsqrt(f2));
                gx = _mm512_mask_mul_pd(gx, sliding, gx, cut);
                gy = _mm512_mask_mul_pd(gy, sliding, gy, cut);
                gz = _mm512_mask_mul_pd(gz, sliding, gz, cut);
                xx = _mm512_mask_mul_pd(xx, sliding, inv_k, o.fmadd(c_t, vtx, gx));
                xy = _mm512_mask_mul_pd(xy, sliding, inv_k, o.fmadd(c_t, vty, gy));
                xz = _mm512_mask_mul_pd(xz, sliding, inv_k, o.fmadd(c_t, vtz, gz));
            }
            gx = _mm512_maskz_mov_pd(touching, gx);
            gy = _mm512_maskz_mov_pd(touching, gy);
            gz = _mm512_maskz_mov_pd(touching, gz);
            if constexpr (Energy) {
                const V work = o.mul(dot(gx, gy, gz, vtx, vty, vtz), dt);
                const V stored = o.mul(o.mul(half, k_t), o.sub(dot(xx, xy, xz, xx, xy, xz), _mm512_load_pd(Sb + q)));
                zdiss = _mm512_mask_sub_pd(zdiss, touching, zdiss, o.add(work, stored));
            }
            // The new histories; the padding's (slot 0) written back as it is now, read
            // here (the first loop read it before this loop's earlier registers wrote
            // theirs). Eight whole-slot stores, in descending lane order: the padding's
            // lanes thus store before a real entry of slot 0 in the same register.
            {
                V hx = xx, hy = xy, hz = xz, hs = o.set1(step);
                if (touching != 0xFF) {
                    V px, py, pz, ps;
                    histories_at(q, px, py, pz, ps);
                    hx = _mm512_mask_mov_pd(px, touching, xx);
                    hy = _mm512_mask_mov_pd(py, touching, xy);
                    hz = _mm512_mask_mov_pd(pz, touching, xz);
                    hs = _mm512_mask_mov_pd(ps, touching, hs);
                }
                __m512d h[4];
                untranspose8(hx, hy, hz, hs, h);
                for (int t = 7; t >= 0; --t) {
                    const __m256d v = t % 2 ? _mm512_extractf64x4_pd(h[t / 2], 1) : _mm512_castpd512_pd256(h[t / 2]);
                    _mm256_store_pd(reinterpret_cast<double*>(history + Ts[q + t]), v);
                }
            }
            _mm512_store_pd(Sx + q, gx);
            _mm512_store_pd(Sy + q, gy);
            _mm512_store_pd(Sz + q, gz);
        }
        // Fourth: the force and the torque of each in its entry's place.
        for (std::size_t q = 0; q < c; q += 8) {
            const V nx = _mm512_load_pd(Nx + q), ny = _mm512_load_pd(Ny + q), nz = _mm512_load_pd(Nz + q);
            const V fn = _mm512_load_pd(Fn + q);
            const V gx = _mm512_load_pd(Sx + q), gy = _mm512_load_pd(Sy + q), gz = _mm512_load_pd(Sz + q);
            // The normal force rounded on its own before the tangential one is added (as
            // it always was: not fused into one multiply-add).
            V fnx = o.mul(fn, nx), fny = o.mul(fn, ny), fnz = o.mul(fn, nz);
            asm("" : "+v"(fnx), "+v"(fny), "+v"(fnz));
            const V fx = o.add(fnx, gx), fy = o.add(fny, gy), fz = o.add(fnz, gz);
            // torque = -R n x F_t, R = 1/2, on both ends.
            const V mhalf = o.set1(-0.5);
            const V tqx = o.mul(mhalf, crossc(ny, nz, gy, gz));
            const V tqy = o.mul(mhalf, crossc(nz, nx, gz, gx));
            const V tqz = o.mul(mhalf, crossc(nx, ny, gx, gy));
            {
                // (F, torque) of entries 2k and 2k + 1 from the halves of f[k] and tq[k].
                __m512d f[4], tq[4];
                untranspose8(fx, fy, fz, zero, f);
                untranspose8(tqx, tqy, tqz, zero, tq);
                for (int k = 0; k < 4; ++k) {
                    _mm512_store_pd(reinterpret_cast<double*>(Ek + Tp[q + 2 * k]), _mm512_shuffle_f64x2(f[k], tq[k], 0x44));
                    _mm512_store_pd(reinterpret_cast<double*>(Ek + Tp[q + 2 * k + 1]), _mm512_shuffle_f64x2(f[k], tq[k], 0xEE));
                }
            }
            if constexpr (Energy) {
                // The force less its spring's: the dashpot's and the tangential force.
                const V fd = o.sub(fn, _mm512_load_pd(Sp + q));
                __m512d d[4];
                untranspose8(o.add(o.mul(fd, nx), gx), o.add(o.mul(fd, ny), gy), o.add(o.mul(fd, nz), gz), zero, d);
                for (int k = 0; k < 4; ++k) {
                    _mm256_store_pd(&Dk[Tp[q + 2 * k]][0], _mm512_castpd512_pd256(d[k]));
                    _mm256_store_pd(&Dk[Tp[q + 2 * k + 1]][0], _mm512_extractf64x4_pd(d[k], 1));
                }
            }
        }
        // Newton pass, in list order over the entries with a force: each one's force
        // added to i's line and taken from j's, its torque added to both. An entry that
        // does not touch adds a zero torque, which changes no sum. (Two 256-bit
        // read-modify-writes per line: one of 512 bits is slower.) Energy: its force less
        // its spring's into `dashpots` too.
        for (std::size_t k = 0; k < a; ++k) {
            const std::uint32_t t = Ac[k];
            const ForceTorque g = Ek[t];
            ForceTorque* si = slot_at(sums, Ai[t]);
            ForceTorque* sj = slot_at(sums, Aj[t]);
            si->f += g.f;
            sj->f -= g.f;
            si->t += g.t;
            sj->t += g.t;
            if constexpr (Energy) {
                *slot_at(dashpots, Ai[t]) += Dk[t];
                *slot_at(dashpots, Aj[t]) -= Dk[t];
            }
        }
    }
    alignas(64) double lanes[8];
    double max_overlap = 0.0;
    _mm512_store_pd(lanes, zmax);
    for (const double l : lanes) max_overlap = std::max(max_overlap, l);
    if constexpr (Energy) {
        _mm512_store_pd(lanes, zdiss);
        for (const double l : lanes) dissipated += l;
    }
    return max_overlap;
}

}  // namespace vibroshear

#endif
