// The pair loop, written once over the contact law: every entry of a segment of the
// contact list (engine/contact_list.hpp) through the law, the forces added to both ends
// (Newton's third law) in list order, so the sums are a fixed function of the state and
// the list. A law is a small value type (engine/contact_law.hpp) evaluated at any vector
// width: normal_force(ops, overlap, v_n) and dissipation(ops, overlap, v_n); a law with
// tangential friction (FrictionalContact) goes through frictional_segment, which also
// keeps the per-contact history and the torques; a scene with size dispersity through
// dispersed_segment (or frictional_segment with Dispersed), scalar loops with each pair's
// radii and m_eff (PairSizes).
//
// A segment goes in chunks of force_chunk entries through up to three passes,
// branch-free, the results kept in L1-sized buffers (PairBuffers):
//  - reach (AVX-512 only): the entries within their own half-step reach of a force
//    now, r < 1 + pad_i + pad_j, pad = dt |u| / 2 kept in each record's position pad
//    (engine/records.hpp; |v_n| <= |u_i| + |u_j|), with their position differences. In
//    the dense state 36 % of the contact list (31 % give a nonzero force; within the
//    fastest sphere's reach, 1 + dt max|u|, were 48 %); the others would give exactly
//    zero (see contact_law.hpp).
//  - force: the law for those entries; the nonzero forces are kept, in list order.
//  - Newton: each kept force added to both ends, in list order.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstring>
#include <vector>

#include "engine/contact_law.hpp"
#include "engine/contact_list.hpp"
#include "engine/kernel_buffers.hpp"
#include "engine/records.hpp"
#include "engine/simd.hpp"

namespace vibroshear {

// The force of a register (or one) of listed entries, on their first spheres (-g on the
// second), from the differences of the two ends' positions (d, shifts applied) and
// dashpot velocities (u): the pair geometry and the law, written once for every width.
template <class Ops>
struct EntryForce {
    typename Ops::V gx, gy, gz, overlap, fn;
    typename Ops::V dissipated;  // by the dashpot over the step (Energy only)
    typename Ops::V dx, dy, dz;  // the dashpot's part of g (Energy only)
};
template <bool Energy = false, class Ops, class Law, class V = typename Ops::V>
inline EntryForce<Ops> entry_force(const Ops& o, const Law& law, V dx, V dy, V dz, V ux, V uy, V uz) {
    const V r2 = o.add(o.add(o.mul(dx, dx), o.mul(dy, dy)), o.mul(dz, dz));
    const V inv_r = o.rsqrt(r2);
    const V overlap = o.sub(o.set1(1.0), o.mul(r2, inv_r));
    const V nx = o.mul(dx, inv_r), ny = o.mul(dy, inv_r), nz = o.mul(dz, inv_r);
    const V vn = o.add(o.add(o.mul(ux, nx), o.mul(uy, ny)), o.mul(uz, nz));
    const V fn = law.normal_force(o, overlap, vn);
    if constexpr (Energy) {
        const V fd = law.dashpot(o, simd::opaque(overlap), simd::opaque(vn));
        return {o.mul(fn, nx), o.mul(fn, ny), o.mul(fn, nz), overlap, fn, law.dissipation(o, overlap, vn),
                o.mul(fd, nx), o.mul(fd, ny), o.mul(fd, nz)};
    } else {
        const V zero = o.set1(0.0);
        return {o.mul(fn, nx), o.mul(fn, ny), o.mul(fn, nz), overlap, fn, zero, zero, zero, zero};
    }
}

#if defined(__AVX512F__) && defined(__AVX512DQ__) && defined(__AVX512VL__)
// The reach pass of the chunk [b, e) of `contacts`, eight entries at a time: the entries
// within their own half-step reach (r < 1 + reach_i + reach_j, the records' reach pads,
// engine/records.hpp, with a relative 1e-12 more in r^2 against rounding; NaN included,
// to be seen) compressed into
// the buffers with their position differences (and, WithSource, their history slots),
// padded to a whole register with two ends at rest two diameters apart (zero force, no
// contact). Returns the padded count (and in `listed`, if given, the count before the
// padding). The positions come from the records' 32-byte
// halves, turned into x, y, z registers by transposes (contiguous loads, no gathers).
template <bool WithSource>
__attribute__((always_inline)) inline std::size_t reach_pass(const ContactList& contacts, std::size_t b, std::size_t e,
                                                             const PairRecord* __restrict P, double Lx, double Ly,
                                                             double* __restrict Ax, double* __restrict Ay,
                                                             double* __restrict Az, std::uint32_t* __restrict Ai,
                                                             std::uint32_t* __restrict Aj, std::uint32_t* __restrict As,
                                                             std::size_t* listed = nullptr) {
    const simd::Avx512 o;
    const std::int8_t* __restrict sx = contacts.sx.data();
    const std::int8_t* __restrict sy = contacts.sy.data();
    const std::uint32_t* __restrict pi = contacts.i.data();
    const std::uint32_t* __restrict pj = contacts.j.data();
    const std::uint32_t* __restrict ps = WithSource ? contacts.source.data() : nullptr;
    auto rec_at = [P](std::uint32_t off) { return record_at(P, off); };
    const __m512d zLx = o.set1(Lx), zLy = o.set1(Ly), one = o.set1(1.0), slack = o.set1(1.0 + 1e-12);
    // The second end's pad negated, so that the difference's pad lane is reach_i + reach_j.
    const __m256d flip = _mm256_castsi256_pd(_mm256_setr_epi64x(0, 0, 0, static_cast<long long>(0x8000000000000000ull)));
    std::size_t m = 0, k = b;
    for (; k + 8 <= e; k += 8) {
        if constexpr (WithSource) {
            constexpr std::size_t ahead = 32;
            if (k + ahead + 8 <= e)
                for (int q = 0; q < 8; ++q) _mm_prefetch(reinterpret_cast<const char*>(rec_at(pj[k + ahead + q])), _MM_HINT_T0);
        }
        __m256d d[8];
        for (int q = 0; q < 8; ++q)
            d[q] = _mm256_sub_pd(_mm256_load_pd(rec_at(pi[k + q])), _mm256_xor_pd(_mm256_load_pd(rec_at(pj[k + q])), flip));
        __m512d dx, dy, dz, w;
        transpose8(d, dx, dy, dz, w);
        // Periodic images (s L is exact, so the fused form rounds as s L + d).
        dx = o.fmadd(_mm512_cvtepi32_pd(_mm256_cvtepi8_epi32(_mm_loadl_epi64(reinterpret_cast<const __m128i*>(sx + k)))), zLx, dx);
        dy = o.fmadd(_mm512_cvtepi32_pd(_mm256_cvtepi8_epi32(_mm_loadl_epi64(reinterpret_cast<const __m128i*>(sy + k)))), zLy, dy);
        const __m512d r2 = o.add(o.add(o.mul(dx, dx), o.mul(dy, dy)), o.mul(dz, dz));
        const __m512d reach = o.add(one, w);
        const __mmask8 in = _mm512_cmp_pd_mask(r2, o.mul(o.mul(reach, reach), slack), _CMP_NGE_UQ);  // NaN in, to be seen
        // Packed by packed_lanes' permutes (engine/records.hpp; one compress of the lane
        // numbers, then a permute per array, against a compress per array: on both
        // dense states about 1 % faster without friction and 3 % with it). The lanes past the
        // packed ones are written over later.
        const PackedLanes lanes = packed_lanes(in);
        auto pack_pd = [&](double* __restrict to, __m512d v) __attribute__((always_inline)) {
            _mm512_storeu_pd(to + m, lanes(v));
        };
        pack_pd(Ax, dx);
        pack_pd(Ay, dy);
        pack_pd(Az, dz);
        auto pack = [&](std::uint32_t* __restrict to, const std::uint32_t* __restrict from) __attribute__((always_inline)) {
            const __m256i v = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(from + k));
            _mm256_storeu_si256(reinterpret_cast<__m256i*>(to + m), lanes(v));
        };
        pack(Ai, pi);
        pack(Aj, pj);
        if constexpr (WithSource) pack(As, ps);
        m += static_cast<std::size_t>(__builtin_popcount(in));
    }
    for (; k < e; ++k) {
        const double* ri = rec_at(pi[k]);
        const double* rj = rec_at(pj[k]);
        const double dx = ri[0] - rj[0] + sx[k] * Lx, dy = ri[1] - rj[1] + sy[k] * Ly, dz = ri[2] - rj[2];
        Ax[m] = dx; Ay[m] = dy; Az[m] = dz; Ai[m] = pi[k]; Aj[m] = pj[k];
        if constexpr (WithSource) As[m] = ps[k];
        const double reach = 1.0 + (ri[3] + rj[3]);
        m += (dx * dx + dy * dy + dz * dz < reach * reach * (1.0 + 1e-12)) ? 1 : 0;
    }
    if (listed) *listed = m;
    for (; m % 8 != 0; ++m) {
        Ax[m] = 2.0; Ay[m] = 0.0; Az[m] = 0.0; Ai[m] = 0; Aj[m] = 0;
        if constexpr (WithSource) As[m] = 0;
    }
    return m;
}
#endif

// The entries [begin, end) of `contacts` with one normal law, on the records' positions
// and dashpot velocities; forces summed into `forces` (one slot per record). Returns the
// largest overlap; adds the dashpots' dissipation over the step to `dissipated` and
// their forces to `dashpots` (one slot per record) (Energy only). (The AVX-512 reach
// pass bounds each entry's reach by the records' reach pads; the other builds run the
// law on every entry.)
template <bool Energy, class Law>
double pair_segment(const Law law_in, const ContactList& contacts, std::size_t begin, std::size_t end,
                    const PairRecord* records, Vec4* forces, PairBuffers& buffers, double Lx, double Ly,
                    double& dissipated, Vec4* dashpots) {
    constexpr std::size_t force_chunk = PairBuffers::force_chunk;
    if constexpr (Energy) buffers.kept.keep_dashpots();
    // Local copies, so that the compiler keeps them in registers: stores through the
    // buffers (vector types may alias anything) would otherwise force reloads.
    const Law law = law_in;
    std::int8_t const* __restrict sx = contacts.sx.data();
    std::int8_t const* __restrict sy = contacts.sy.data();
    std::uint32_t const* __restrict pi = contacts.i.data();
    std::uint32_t const* __restrict pj = contacts.j.data();
    double* __restrict Gx = buffers.kept.gx.data();
    double* __restrict Gy = buffers.kept.gy.data();
    double* __restrict Gz = buffers.kept.gz.data();
    std::uint32_t* __restrict Gi = buffers.kept.i.data();
    std::uint32_t* __restrict Gj = buffers.kept.j.data();
    double* __restrict Dx = buffers.kept.dx.data();
    double* __restrict Dy = buffers.kept.dy.data();
    double* __restrict Dz = buffers.kept.dz.data();
    const PairRecord* __restrict P = records;
    Vec4* __restrict slots = forces;
    auto rec_at = [P](std::uint32_t o) { return record_at(P, o); };
    auto force_at = [slots](std::uint32_t o) { return reinterpret_cast<Vec4*>(reinterpret_cast<char*>(slots) + o); };
    std::size_t kept = 0;  // entries in the kept buffers
    double max_overlap = 0.0;
    auto newton_pass = [&]() __attribute__((always_inline)) {
        for (std::size_t q = 0; q < kept; ++q) {
            const Vec4 g = {Gx[q], Gy[q], Gz[q], 0.0};
            *force_at(Gi[q]) += g;
            *force_at(Gj[q]) -= g;
            if constexpr (Energy) {
                const Vec4 d = {Dx[q], Dy[q], Dz[q], 0.0};
                *slot_at(dashpots, Gi[q]) += d;
                *slot_at(dashpots, Gj[q]) -= d;
            }
        }
        kept = 0;
    };
    // One entry, any processor.
    [[maybe_unused]] auto entry = [&](std::size_t k) __attribute__((always_inline)) {
        const double* ri = rec_at(pi[k]);
        const double* rj = rec_at(pj[k]);
        const EntryForce<simd::Scalar> g =
            entry_force<Energy>(simd::Scalar{}, law, ri[0] - rj[0] + sx[k] * Lx, ri[1] - rj[1] + sy[k] * Ly, ri[2] - rj[2],
                        ri[4] - rj[4], ri[5] - rj[5], ri[6] - rj[6]);
        Gx[kept] = g.gx; Gy[kept] = g.gy; Gz[kept] = g.gz;
        Gi[kept] = pi[k]; Gj[kept] = pj[k];
        if constexpr (Energy) Dx[kept] = g.dx, Dy[kept] = g.dy, Dz[kept] = g.dz;
        ++kept;
        max_overlap = std::max(max_overlap, g.overlap);
        if constexpr (Energy) dissipated += g.dissipated;
    };
#if defined(__AVX512F__) && defined(__AVX512DQ__) && defined(__AVX512VL__)
    // Eight entries at a time. The reach pass reads the 32-byte position halves of
    // the records, the force pass the dashpot halves: each 8 x 4 block is turned
    // into x, y, z registers of the eight entries with 128-bit inserts, in-lane
    // unpacks and two-source permutes (contiguous loads and shuffles, no gathers).
    const simd::Avx512 o;
    __m512d zmax = o.set1(0.0), zdiss = o.set1(0.0);
    double* __restrict Ax = buffers.reach.dx.data();
    double* __restrict Ay = buffers.reach.dy.data();
    double* __restrict Az = buffers.reach.dz.data();
    std::uint32_t* __restrict Ai = buffers.reach.i.data();
    std::uint32_t* __restrict Aj = buffers.reach.j.data();
    for (std::size_t b = begin; b < end; b += force_chunk) {
        const std::size_t e = std::min(end, b + force_chunk);
        const std::size_t m = reach_pass<false>(contacts, b, e, P, Lx, Ly, Ax, Ay, Az, Ai, Aj, nullptr);
        // Force pass.
        for (std::size_t q = 0; q < m; q += 8) {
            __m256d d[8];
            for (int t = 0; t < 8; ++t) d[t] = _mm256_sub_pd(_mm256_load_pd(rec_at(Ai[q + t]) + 4), _mm256_load_pd(rec_at(Aj[q + t]) + 4));
            __m512d ux, uy, uz;
            transpose8(d, ux, uy, uz);
            const EntryForce<simd::Avx512> g =
                entry_force<Energy>(o, law, _mm512_loadu_pd(Ax + q), _mm512_loadu_pd(Ay + q), _mm512_loadu_pd(Az + q), ux, uy, uz);
            zmax = o.max(zmax, g.overlap);
            if constexpr (Energy) zdiss = o.add(zdiss, g.dissipated);
            const __mmask8 nonzero = _mm512_cmp_pd_mask(g.fn, o.set1(0.0), _CMP_NEQ_UQ);  // NaN kept, to be seen
            const PackedLanes lanes = packed_lanes(nonzero);
            _mm512_storeu_pd(Gx + kept, lanes(g.gx));
            _mm512_storeu_pd(Gy + kept, lanes(g.gy));
            _mm512_storeu_pd(Gz + kept, lanes(g.gz));
            if constexpr (Energy) {
                _mm512_storeu_pd(Dx + kept, lanes(g.dx));
                _mm512_storeu_pd(Dy + kept, lanes(g.dy));
                _mm512_storeu_pd(Dz + kept, lanes(g.dz));
            }
            _mm256_storeu_si256(reinterpret_cast<__m256i*>(Gi + kept), lanes(_mm256_loadu_si256(reinterpret_cast<const __m256i*>(Ai + q))));
            _mm256_storeu_si256(reinterpret_cast<__m256i*>(Gj + kept), lanes(_mm256_loadu_si256(reinterpret_cast<const __m256i*>(Aj + q))));
            kept += static_cast<std::size_t>(__builtin_popcount(nonzero));
        }
        newton_pass();
    }
    alignas(64) double lanes[8];
    _mm512_store_pd(lanes, zmax);
    for (const double l : lanes) max_overlap = std::max(max_overlap, l);
    if constexpr (Energy) {
        _mm512_store_pd(lanes, zdiss);
        for (const double l : lanes) dissipated += l;
    }
#elif defined(__AVX2__)
    // Four entries at a time, every one through the law: each entry's record
    // differences (r_i - r_j and u_i - u_j, as x y z pad) transposed into x, y and z
    // registers of the four (contiguous loads and shuffles, no gathers).
    const simd::Avx2 o;
    auto transpose = [](__m256d d0, __m256d d1, __m256d d2, __m256d d3, __m256d& x, __m256d& y, __m256d& z) __attribute__((always_inline)) {
        const __m256d t0 = _mm256_unpacklo_pd(d0, d1);  // x0 x1 z0 z1
        const __m256d t1 = _mm256_unpackhi_pd(d0, d1);  // y0 y1 w0 w1
        const __m256d t2 = _mm256_unpacklo_pd(d2, d3);  // x2 x3 z2 z3
        const __m256d t3 = _mm256_unpackhi_pd(d2, d3);  // y2 y3 w2 w3
        x = _mm256_permute2f128_pd(t0, t2, 0x20);
        y = _mm256_permute2f128_pd(t1, t3, 0x20);
        z = _mm256_permute2f128_pd(t0, t2, 0x31);
    };
    const __m256d vLx = o.set1(Lx), vLy = o.set1(Ly);
    __m256d vmax = o.set1(0.0), vdiss = o.set1(0.0);
    for (std::size_t b = begin; b < end; b += force_chunk) {
        const std::size_t e = std::min(end, b + force_chunk);
        std::size_t k = b;
        for (; k + 4 <= e; k += 4) {
            const double *ri0 = rec_at(pi[k]), *ri1 = rec_at(pi[k + 1]), *ri2 = rec_at(pi[k + 2]), *ri3 = rec_at(pi[k + 3]);
            const double *rj0 = rec_at(pj[k]), *rj1 = rec_at(pj[k + 1]), *rj2 = rec_at(pj[k + 2]), *rj3 = rec_at(pj[k + 3]);
            __m256d dx, dy, dz, ux, uy, uz;
            transpose(o.sub(_mm256_load_pd(ri0), _mm256_load_pd(rj0)), o.sub(_mm256_load_pd(ri1), _mm256_load_pd(rj1)),
                      o.sub(_mm256_load_pd(ri2), _mm256_load_pd(rj2)), o.sub(_mm256_load_pd(ri3), _mm256_load_pd(rj3)), dx, dy, dz);
            transpose(o.sub(_mm256_load_pd(ri0 + 4), _mm256_load_pd(rj0 + 4)), o.sub(_mm256_load_pd(ri1 + 4), _mm256_load_pd(rj1 + 4)),
                      o.sub(_mm256_load_pd(ri2 + 4), _mm256_load_pd(rj2 + 4)), o.sub(_mm256_load_pd(ri3 + 4), _mm256_load_pd(rj3 + 4)), ux, uy, uz);
            std::int32_t sxk, syk;
            std::memcpy(&sxk, sx + k, 4);
            std::memcpy(&syk, sy + k, 4);
            dx = o.fmadd(_mm256_cvtepi32_pd(_mm_cvtepi8_epi32(_mm_cvtsi32_si128(sxk))), vLx, dx);
            dy = o.fmadd(_mm256_cvtepi32_pd(_mm_cvtepi8_epi32(_mm_cvtsi32_si128(syk))), vLy, dy);
            const EntryForce<simd::Avx2> g = entry_force<Energy>(o, law, dx, dy, dz, ux, uy, uz);
            vmax = o.max(vmax, g.overlap);
            if constexpr (Energy) vdiss = o.add(vdiss, g.dissipated);
            _mm256_storeu_pd(Gx + kept, g.gx);
            _mm256_storeu_pd(Gy + kept, g.gy);
            _mm256_storeu_pd(Gz + kept, g.gz);
            if constexpr (Energy) {
                _mm256_storeu_pd(Dx + kept, g.dx);
                _mm256_storeu_pd(Dy + kept, g.dy);
                _mm256_storeu_pd(Dz + kept, g.dz);
            }
            std::memcpy(Gi + kept, pi + k, 4 * sizeof(std::uint32_t));
            std::memcpy(Gj + kept, pj + k, 4 * sizeof(std::uint32_t));
            kept += 4;
        }
        for (; k < e; ++k) entry(k);
        newton_pass();
    }
    alignas(32) double lanes[4];
    _mm256_store_pd(lanes, vmax);
    for (const double l : lanes) max_overlap = std::max(max_overlap, l);
    if constexpr (Energy) {
        _mm256_store_pd(lanes, vdiss);
        for (const double l : lanes) dissipated += l;
    }
#else
    for (std::size_t b = begin; b < end; b += force_chunk) {
        const std::size_t e = std::min(end, b + force_chunk);
        for (std::size_t k = b; k < e; ++k) entry(k);
        newton_pass();
    }
#endif
    return max_overlap;
}


// The entries [begin, end) of a scene with size dispersity, frictionless, one at a time
// (the overlap R_i + R_j - r and each pair's dashpot, PairSizes): as pair_segment, in
// list order. `reach`: 1 + the half-step reach of a force beyond contact.
template <bool Energy, class Law>
double dispersed_segment(const Law law_in, const PairSizes& sizes, const ContactList& contacts, std::size_t begin,
                         std::size_t end, double reach, const PairRecord* records, Vec4* forces, double Lx, double Ly,
                         double& dissipated, Vec4* dashpots) {
    const double beyond = reach - 1.0;
    double max_overlap = 0.0;
    for (std::size_t k = begin; k < end; ++k) {
        const std::uint32_t oi = contacts.i[k], oj = contacts.j[k];
        const double* ri = record_at(records, oi);
        const double* rj = record_at(records, oj);
        const double dx = ri[0] - rj[0] + contacts.sx[k] * Lx, dy = ri[1] - rj[1] + contacts.sy[k] * Ly, dz = ri[2] - rj[2];
        const double r2 = dx * dx + dy * dy + dz * dz;
        const double contact = sizes.contact(oi, oj), out = contact + beyond;
        if (r2 >= out * out * (1.0 + 1e-12)) continue;  // exactly zero force (a NaN goes on, to be seen)
        const double inv_r = 1.0 / std::sqrt(r2);
        const double overlap = contact - r2 * inv_r;
        const double nx = dx * inv_r, ny = dy * inv_r, nz = dz * inv_r;
        const double vn = (ri[4] - rj[4]) * nx + (ri[5] - rj[5]) * ny + (ri[6] - rj[6]) * nz;
        Law law = law_in;
        law.c = sizes.c_unit * sizes.sqrt_m_eff(oi, oj);
        const double fn = law.normal_force(overlap, vn);
        const Vec4 f = {fn * nx, fn * ny, fn * nz, 0.0};
        *slot_at(forces, oi) += f;
        *slot_at(forces, oj) -= f;
        if constexpr (Energy) {
            dissipated += law.dissipation(overlap, vn);
            const double fd = law.dashpot(simd::Scalar{}, simd::opaque(overlap), simd::opaque(vn));
            const Vec4 d = {fd * nx, fd * ny, fd * nz, 0.0};
            *slot_at(dashpots, oi) += d;
            *slot_at(dashpots, oj) -= d;
        }
        max_overlap = std::max(max_overlap, overlap);
    }
    return max_overlap;
}

// Frictional entries (TangentialSpring beside the normal law), one at a time: the
// normal law and geometry as in pair_segment, and for overlapping entries the
// tangential force from the contact's history (`history`, one Vec4 per Verlet entry
// named by contacts.source: xi in x y z, in the pad the step it was last updated).
// A history counts only if updated at the previous step (`step` - 1): a contact that
// was broken, even for a step, starts again from zero. Forces and torques summed into
// `sums` (one ForceTorque slot per record; the wall records' torques are not used);
// `spins`: the predicted spins and the spins of the last drift (half-step), per record
// (zero for wall records); `drift`: the velocities of the last drift. Energy: also the
// dissipation into `dissipated`, and into `dashpots` (per record) the forces it counts.
//
// Dispersed (size dispersity, `sizes`): the overlap R_i + R_j - r, each pair's dashpots
// (PairSizes), R_i w_i + R_j w_j in the contact points' velocity and the torques
// -R n x F_t of each sphere's own radius.
template <bool Energy, class Law, bool Dispersed = false>
double frictional_segment(const Law law_in, const TangentialSpring tangential_in, const ContactList& contacts, std::size_t begin,
                          std::size_t end, double reach, const PairRecord* records, const Spin* spins, const Vec4* drift,
                          ForceTorque* sums, Vec4* history, double step, double Lx,
                          double Ly, double& dissipated, Vec4* dashpots = nullptr, const PairSizes& sizes = {}) {
    using V3 = TangentialSpring::V3;
    const double reach2 = reach * reach * (1.0 + 1e-12), previous = step - 1.0, beyond = reach - 1.0;
    const auto v3 = [](const Vec4& a) { return V3{a[0], a[1], a[2]}; };
    double max_overlap = 0.0;
    const std::uint32_t* __restrict ci = contacts.i.data();
    const std::uint32_t* __restrict cj = contacts.j.data();
    const std::int8_t* __restrict csx = contacts.sx.data();
    const std::int8_t* __restrict csy = contacts.sy.data();
    const std::uint32_t* __restrict source = contacts.source.data();
    for (std::size_t k = begin; k < end; ++k) {
        const std::uint32_t oi = ci[k], oj = cj[k];
        const double* ri = record_at(records, oi);
        const double* rj = record_at(records, oj);
        const V3 d = {ri[0] - rj[0] + csx[k] * Lx, ri[1] - rj[1] + csy[k] * Ly, ri[2] - rj[2]};
        const double r2 = dot(d, d);
        Law law = law_in;
        TangentialSpring tangential = tangential_in;
        double contact = 1.0;
        if constexpr (Dispersed) {
            contact = sizes.contact(oi, oj);
            const double out = contact + beyond;
            if (r2 >= out * out * (1.0 + 1e-12)) continue;
            const double root_m = sizes.sqrt_m_eff(oi, oj);
            law.c = sizes.c_unit * root_m;
            tangential.c = sizes.ct_unit * root_m;
        } else {
            if (r2 >= reach2) continue;  // exactly zero force (a NaN goes on, to be seen)
        }
        const double inv_r = 1.0 / std::sqrt(r2);
        const double overlap = contact - r2 * inv_r;
        const V3 n = inv_r * d;
        const V3 u = {ri[4] - rj[4], ri[5] - rj[5], ri[6] - rj[6]};
        const double vn = dot(u, n);
        const double fn = law.normal_force(overlap, vn);
        if constexpr (Energy) dissipated += law.dissipation(overlap, vn);
        V3 f = fn * n;
        // (Energy) The forces whose work `dissipated` counts: the normal dashpot's and the
        // whole tangential force (its spring's stored energy is taken out there).
        [[maybe_unused]] V3 damping = {0.0, 0.0, 0.0};
        if constexpr (Energy) damping = law.dashpot(simd::Scalar{}, simd::opaque(overlap), simd::opaque(vn)) * n;
        max_overlap = std::max(max_overlap, overlap);
        if (overlap > 0.0) {
            Vec4& h = history[source[k]];
            const bool live = h[3] == previous;
            const V3 xi = live ? v3(h) : V3{0.0, 0.0, 0.0};
            const double dt = tangential.dt, elapsed = live || vn >= 0.0 ? dt : std::min(dt, overlap / -vn);
            // R_i w_i + R_j w_j (R = d/2 for all without dispersity: 0.5 (w_i + w_j)).
            [[maybe_unused]] double Ri = 0.5, Rj = 0.5;
            V3 w, w_drift;
            const Spin& si = *slot_at(spins, oi);
            const Spin& sj = *slot_at(spins, oj);
            if constexpr (Dispersed) {
                Ri = sizes.radius[oi >> 5];
                Rj = sizes.radius[oj >> 5];
                w = Ri * v3(si.predicted) + Rj * v3(sj.predicted);
                w_drift = Ri * v3(si.drift) + Rj * v3(sj.drift);
            } else {
                w = 0.5 * (v3(si.predicted) + v3(sj.predicted));
                w_drift = 0.5 * (v3(si.drift) + v3(sj.drift));
            }
            const V3 u_drift = v3(*slot_at(drift, oi)) - v3(*slot_at(drift, oj));
            const TangentialSpring::Result t =
                tangential.evaluate(xi, n, u + cross(n, w), u_drift + cross(n, w_drift), fn, elapsed);
            h = Vec4{t.xi.x, t.xi.y, t.xi.z, step};
            f = f + t.force;
            const V3 arm = -1.0 * cross(n, t.force);
            const V3 ti = Ri * arm, tj = Rj * arm;
            slot_at(sums, oi)->t += Vec4{ti.x, ti.y, ti.z, 0.0};
            slot_at(sums, oj)->t += Vec4{tj.x, tj.y, tj.z, 0.0};
            if constexpr (Energy) {
                dissipated += t.dissipated;
                damping = damping + t.force;
            }
        }
        const Vec4 fv = {f.x, f.y, f.z, 0.0};
        slot_at(sums, oi)->f += fv;
        slot_at(sums, oj)->f -= fv;
        if constexpr (Energy) {
            const Vec4 g = {damping.x, damping.y, damping.z, 0.0};
            *slot_at(dashpots, oi) += g;
            *slot_at(dashpots, oj) -= g;
        }
    }
    return max_overlap;
}

}  // namespace vibroshear
