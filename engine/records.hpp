// What the force passes read and write per sphere, shared by the system (state and
// integration), the contact list (engine/contact_list.hpp) and the pair loop
// (engine/pair_loop.hpp).
#pragma once

#include <cmath>
#include <cstddef>
#include <cstdint>

#if defined(__AVX2__)
#include <immintrin.h>
#endif

namespace vibroshear {

// Four doubles x y z 0 in one 32-byte slot (a 256-bit register): with the pad lane
// zero, a sphere's vector is one load and one store, and the pad never enters a result.
using Vec4 = double __attribute__((vector_size(32)));

// What the pair loop reads of one sphere, in one 64-byte cache line: its position and
// the velocity its dashpots see (the predicted full-step velocity, see System::run). A
// pair then touches two cache lines instead of six gathers from separate arrays.
// Flowing spheres first, then the vibrating plane's wall spheres, then the shearing
// plane's.
//
// The position's pad holds the record's own half-step reach, at least dt |u| / 2 (its
// reach pad): a pair's dashpot reaches no farther than dt |u_i - u_j| / 2 <= pad_i + pad_j
// beyond contact (contact_law.hpp), so the AVX-512 reach pass keeps only the entries
// within their own two reaches instead of within twice the fastest sphere's. Every
// other use of r takes its x y z alone.
struct alignas(64) PairRecord {
    Vec4 r, u;
};

// The reach pad of a record whose dashpot velocity is u (x y z 0) at time step dt.
inline double reach_pad(const double* u, double dt) {
    return 0.5 * dt * std::sqrt((u[0] * u[0] + u[1] * u[1]) + u[2] * u[2]);
}

// What the pair loop sums per sphere with friction, in one 64-byte cache line: the
// force and the torque, so that a contact's end is one read-modify-write of a line
// (as x y z 0 each). Per record, as PairRecord.
struct alignas(64) ForceTorque {
    Vec4 f, t;
};

// A record's spins with friction, in one 64-byte line: the predicted spin its
// dashpots see and the spin of the last drift (half-step), which moves the tangential
// springs; the pair loop adds both of a contact's two ends in one 512-bit add, and the
// kick-drift pass writes them in one line (walls: zero). Per record, as PairRecord.
struct alignas(64) Spin {
    Vec4 predicted, drift;
};

// A record's doubles (position at +0, dashpot velocity at +4) from its offset o = 32 i
// in the contact and Verlet lists: the records are 64 bytes, the offsets count 32.
inline const double* record_at(const PairRecord* records, std::uint32_t o) {
    static_assert(sizeof(PairRecord) == 64);
    return reinterpret_cast<const double*>(reinterpret_cast<const char*>(records) + 2 * std::size_t{o});
}
// The slot of a per-record array of Vec4 (forces, torques, spins) at the same offset.
inline Vec4* slot_at(Vec4* slots, std::uint32_t o) { return reinterpret_cast<Vec4*>(reinterpret_cast<char*>(slots) + o); }
inline const Vec4* slot_at(const Vec4* slots, std::uint32_t o) {
    return reinterpret_cast<const Vec4*>(reinterpret_cast<const char*>(slots) + o);
}
// The force and torque slot, and the spins, of a record at the same offset (64 bytes a record).
inline ForceTorque* slot_at(ForceTorque* slots, std::uint32_t o) {
    static_assert(sizeof(ForceTorque) == 64);
    return reinterpret_cast<ForceTorque*>(reinterpret_cast<char*>(slots) + 2 * std::size_t{o});
}
inline const Spin* slot_at(const Spin* slots, std::uint32_t o) {
    static_assert(sizeof(Spin) == 64);
    return reinterpret_cast<const Spin*>(reinterpret_cast<const char*>(slots) + 2 * std::size_t{o});
}

#if defined(__AVX512F__) && defined(__AVX512DQ__) && defined(__AVX512VL__)
// Eight x y z 0 vectors (one per entry) into x, y and z registers of the eight, with
// 128-bit inserts, in-lane unpacks and two-source permutes.
__attribute__((always_inline)) inline void transpose8(const __m256d* d, __m512d& x, __m512d& y, __m512d& z) {
    const __m512d d01 = _mm512_insertf64x4(_mm512_castpd256_pd512(d[0]), d[1], 1);  // x0 y0 z0 0 x1 y1 z1 0
    const __m512d d23 = _mm512_insertf64x4(_mm512_castpd256_pd512(d[2]), d[3], 1);
    const __m512d d45 = _mm512_insertf64x4(_mm512_castpd256_pd512(d[4]), d[5], 1);
    const __m512d d67 = _mm512_insertf64x4(_mm512_castpd256_pd512(d[6]), d[7], 1);
    const __m512d a = _mm512_unpacklo_pd(d01, d23), b = _mm512_unpacklo_pd(d45, d67);  // x0 x2 z0 z2 x1 x3 z1 z3
    const __m512d c = _mm512_unpackhi_pd(d01, d23), e = _mm512_unpackhi_pd(d45, d67);  // y0 y2 0 0 y1 y3 0 0
    const __m512i first = _mm512_setr_epi64(0, 4, 1, 5, 8, 12, 9, 13), third = _mm512_setr_epi64(2, 6, 3, 7, 10, 14, 11, 15);
    x = _mm512_permutex2var_pd(a, first, b);
    y = _mm512_permutex2var_pd(c, first, e);
    z = _mm512_permutex2var_pd(a, third, b);
}
// The same with the fourth lanes too (a Vec4 that uses its pad, as the contact histories).
__attribute__((always_inline)) inline void transpose8(const __m256d* d, __m512d& x, __m512d& y, __m512d& z, __m512d& w) {
    const __m512d d01 = _mm512_insertf64x4(_mm512_castpd256_pd512(d[0]), d[1], 1);
    const __m512d d23 = _mm512_insertf64x4(_mm512_castpd256_pd512(d[2]), d[3], 1);
    const __m512d d45 = _mm512_insertf64x4(_mm512_castpd256_pd512(d[4]), d[5], 1);
    const __m512d d67 = _mm512_insertf64x4(_mm512_castpd256_pd512(d[6]), d[7], 1);
    const __m512d a = _mm512_unpacklo_pd(d01, d23), b = _mm512_unpacklo_pd(d45, d67);  // x0 x2 z0 z2 x1 x3 z1 z3
    const __m512d c = _mm512_unpackhi_pd(d01, d23), e = _mm512_unpackhi_pd(d45, d67);  // y0 y2 w0 w2 y1 y3 w1 w3
    const __m512i first = _mm512_setr_epi64(0, 4, 1, 5, 8, 12, 9, 13), third = _mm512_setr_epi64(2, 6, 3, 7, 10, 14, 11, 15);
    x = _mm512_permutex2var_pd(a, first, b);
    y = _mm512_permutex2var_pd(c, first, e);
    z = _mm512_permutex2var_pd(a, third, b);
    w = _mm512_permutex2var_pd(c, third, e);
}
// Eight pairs of x y z 0 vectors, one pair per 512-bit register (as a Spin line: a in
// the low half, b in the high), into the x, y and z registers of the eight a and of the
// eight b: in-lane unpacks, then 128-bit shuffles (20 shuffles in all, as two transpose8).
__attribute__((always_inline)) inline void transpose8_pairs(const __m512d* d, __m512d& ax, __m512d& ay, __m512d& az,
                                                            __m512d& bx, __m512d& by, __m512d& bz) {
    // Of d[0] and d[1], by 128-bit lanes: (a0x a1x) (a0z a1z) (b0x b1x) (b0z b1z), and
    // (a0y a1y) (0 0) (b0y b1y) (0 0).
    const __m512d l01 = _mm512_unpacklo_pd(d[0], d[1]), l23 = _mm512_unpacklo_pd(d[2], d[3]);
    const __m512d l45 = _mm512_unpacklo_pd(d[4], d[5]), l67 = _mm512_unpacklo_pd(d[6], d[7]);
    const __m512d h01 = _mm512_unpackhi_pd(d[0], d[1]), h23 = _mm512_unpackhi_pd(d[2], d[3]);
    const __m512d h45 = _mm512_unpackhi_pd(d[4], d[5]), h67 = _mm512_unpackhi_pd(d[6], d[7]);
    constexpr int even = 0x88, odd = 0xDD;  // 128-bit lanes 0 2 of each source; 1 3 of each
    const __m512d x03 = _mm512_shuffle_f64x2(l01, l23, even), x47 = _mm512_shuffle_f64x2(l45, l67, even);  // a x, b x
    const __m512d z03 = _mm512_shuffle_f64x2(l01, l23, odd), z47 = _mm512_shuffle_f64x2(l45, l67, odd);    // a z, b z
    const __m512d y03 = _mm512_shuffle_f64x2(h01, h23, even), y47 = _mm512_shuffle_f64x2(h45, h67, even);  // a y, b y
    ax = _mm512_shuffle_f64x2(x03, x47, even);
    bx = _mm512_shuffle_f64x2(x03, x47, odd);
    ay = _mm512_shuffle_f64x2(y03, y47, even);
    by = _mm512_shuffle_f64x2(y03, y47, odd);
    az = _mm512_shuffle_f64x2(z03, z47, even);
    bz = _mm512_shuffle_f64x2(z03, z47, odd);
}
// Packing the selected lanes of registers to their front, as a compress does, by one
// compress of the lane numbers and then a permute per register (a compress is two
// micro-operations of the shuffle port, a permute one): the permute indices for 64-bit
// lanes of a 512-bit register and 32-bit lanes of a 256-bit one. The lanes past the
// packed ones hold lane 0's value.
struct PackedLanes {
    __m512i wide;   // for __m512d
    __m256i narrow; // for __m256i of 32-bit lanes
    __m512d operator()(__m512d v) const { return _mm512_permutexvar_pd(wide, v); }
    __m256i operator()(__m256i v) const { return _mm256_permutexvar_epi32(narrow, v); }
};
__attribute__((always_inline)) inline PackedLanes packed_lanes(__mmask8 selected) {
    const __m512i lanes = _mm512_maskz_compress_epi64(selected, _mm512_setr_epi64(0, 1, 2, 3, 4, 5, 6, 7));
    return {lanes, _mm512_cvtepi64_epi32(lanes)};
}
// The inverse: x, y, z, w registers of eight entries into their eight x y z w vectors,
// two to a register in entry order (v[k] = entries 2k and 2k + 1), by eight
// two-source permutes.
__attribute__((always_inline)) inline void untranspose8(__m512d x, __m512d y, __m512d z, __m512d w, __m512d* v) {
    const __m512i low = _mm512_setr_epi64(0, 8, 1, 9, 2, 10, 3, 11), high = _mm512_setr_epi64(4, 12, 5, 13, 6, 14, 7, 15);
    const __m512d xy0 = _mm512_permutex2var_pd(x, low, y), xy1 = _mm512_permutex2var_pd(x, high, y);  // x0 y0 x1 y1 ...
    const __m512d zw0 = _mm512_permutex2var_pd(z, low, w), zw1 = _mm512_permutex2var_pd(z, high, w);
    const __m512i even = _mm512_setr_epi64(0, 1, 8, 9, 2, 3, 10, 11), odd = _mm512_setr_epi64(4, 5, 12, 13, 6, 7, 14, 15);
    v[0] = _mm512_permutex2var_pd(xy0, even, zw0);
    v[1] = _mm512_permutex2var_pd(xy0, odd, zw0);
    v[2] = _mm512_permutex2var_pd(xy1, even, zw1);
    v[3] = _mm512_permutex2var_pd(xy1, odd, zw1);
}
#endif

}  // namespace vibroshear
