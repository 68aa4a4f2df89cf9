#include "engine/contact_list.hpp"

#include <algorithm>
#include <cmath>

namespace vibroshear {

void VerletEntries::set_pairs(const NeighbourList& list, int n) {
    pair_i.resize(list.pairs());
    for (int i = 0; i < n; ++i)
        std::fill(pair_i.begin() + list.first()[i], pair_i.begin() + list.first()[i + 1], static_cast<std::uint32_t>(i) * 32u);
    pair_j.resize(list.pairs());
    for (std::size_t k = 0; k < list.pairs(); ++k) pair_j[k] = static_cast<std::uint32_t>(list.partner()[k]) * 32u;
    pair_sx.assign(list.shift_x().begin(), list.shift_x().end());
    pair_sy.assign(list.shift_y().begin(), list.shift_y().end());
}

void VerletEntries::clear_walls() {
    wall_i.clear(); wall_j.clear(); wall_sx.clear(); wall_sy.clear();
}

void VerletEntries::add_wall(std::uint32_t sphere, std::uint32_t record, std::int8_t sx, std::int8_t sy) {
    wall_i.push_back(sphere);
    wall_j.push_back(record);
    wall_sx.push_back(sx);
    wall_sy.push_back(sy);
}

std::size_t VerletEntries::bytes() const {
    return (pair_i.capacity() + pair_j.capacity() + wall_i.capacity() + wall_j.capacity()) * sizeof(std::uint32_t) +
           pair_sx.capacity() + pair_sy.capacity() + wall_sx.capacity() + wall_sy.capacity();
}

std::size_t ContactList::bytes() const {
    return (i.capacity() + j.capacity() + source.capacity()) * sizeof(std::uint32_t) + sx.capacity() + sy.capacity();
}

// Exactness (the caller's part, System::run): a listed pair interacts only while it
// overlaps or is within the dashpot's half-step reach; a pair left out was at least
// d + margin apart at the build (d: the largest contact distance, `contact`), so the list holds every pair that can interact while
// twice the largest displacement since the build plus that reach stays below the margin.
void ContactList::build(const VerletEntries& verlet, const PairRecord* records, double Lx, double Ly, double margin_in,
                        bool with_sources, double contact) {
    margin = margin_in;
    const double reach = contact + margin, reach2 = reach * reach * (1.0 + 1e-12);
    // Sized for the whole half list and the wall entries (+ 8: full-width stores), the
    // pairs filled branch-free: every entry is written, the count advances only for
    // those kept.
    const std::size_t pairs = verlet.pairs(), walls = verlet.walls(), capacity = pairs + walls + 8;
    auto fit = [capacity](auto& v) {
        if (v.size() >= capacity) return;
        if (v.capacity() < capacity) v.reserve(capacity + capacity / 8);  // not the doubling of resize
        v.resize(capacity);
    };
    fit(i); fit(j); fit(sx); fit(sy);
    if (with_sources) fit(source);
    const std::uint32_t* __restrict vi = verlet.pair_i.data();
    const std::uint32_t* __restrict vj = verlet.pair_j.data();
    const std::int8_t* __restrict vsx = verlet.pair_sx.data();
    const std::int8_t* __restrict vsy = verlet.pair_sy.data();
    const PairRecord* __restrict P = records;
    std::uint32_t* __restrict ci = i.data();
    std::uint32_t* __restrict cj = j.data();
    std::int8_t* __restrict csx = sx.data();
    std::int8_t* __restrict csy = sy.data();
    std::size_t c = 0, k = 0;
#if defined(__AVX512F__) && defined(__AVX512DQ__) && defined(__AVX512VL__)
    // Eight entries at a time: positions from the records' 32-byte halves, transposed;
    // the entries within reach of the eight starting at `at`, and their image shifts.
    const __m512d zLx = _mm512_set1_pd(Lx), zLy = _mm512_set1_pd(Ly), zreach2 = _mm512_set1_pd(reach2);
    const auto within_reach = [&](std::size_t at, __m512i& s8x, __m512i& s8y) __attribute__((always_inline)) {
        __m256d d[8];
        for (int q = 0; q < 8; ++q) d[q] = _mm256_sub_pd(_mm256_load_pd(record_at(P, vi[at + q])), _mm256_load_pd(record_at(P, vj[at + q])));
        __m512d dx, dy, dz;
        transpose8(d, dx, dy, dz);
        s8x = _mm512_cvtepi8_epi32(_mm_loadl_epi64(reinterpret_cast<const __m128i*>(vsx + at)));
        s8y = _mm512_cvtepi8_epi32(_mm_loadl_epi64(reinterpret_cast<const __m128i*>(vsy + at)));
        dx = _mm512_fmadd_pd(_mm512_cvtepi32_pd(_mm512_castsi512_si256(s8x)), zLx, dx);
        dy = _mm512_fmadd_pd(_mm512_cvtepi32_pd(_mm512_castsi512_si256(s8y)), zLy, dy);
        const __m512d r2 = _mm512_fmadd_pd(dz, dz, _mm512_fmadd_pd(dy, dy, _mm512_mul_pd(dx, dx)));
        return _mm512_cmp_pd_mask(r2, zreach2, _CMP_LT_OQ);
    };
    if (!with_sources) {
        // The kept entries packed with register-form compresses.
        for (; k + 8 <= pairs; k += 8) {
            __m512i s8x, s8y;
            const __mmask8 keep = within_reach(k, s8x, s8y);
            const __m256i oi = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(vi + k));
            const __m256i oj = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(vj + k));
            _mm256_storeu_si256(reinterpret_cast<__m256i*>(ci + c), _mm256_maskz_compress_epi32(keep, oi));
            _mm256_storeu_si256(reinterpret_cast<__m256i*>(cj + c), _mm256_maskz_compress_epi32(keep, oj));
            _mm_storel_epi64(reinterpret_cast<__m128i*>(csx + c), _mm512_cvtepi32_epi8(_mm512_maskz_compress_epi32(keep, s8x)));
            _mm_storel_epi64(reinterpret_cast<__m128i*>(csy + c), _mm512_cvtepi32_epi8(_mm512_maskz_compress_epi32(keep, s8y)));
            c += static_cast<std::size_t>(__builtin_popcount(keep));
        }
    } else {
        // The same with each kept entry's Verlet entry (its history slot), packed by one
        // compress of the lane numbers and a permute per register.
        std::uint32_t* __restrict cs = source.data();
        const __m256i iota = _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7);
        for (; k + 8 <= pairs; k += 8) {
            __m512i s8x, s8y;
            const __mmask8 keep = within_reach(k, s8x, s8y);
            const __m256i lanes = _mm256_maskz_compress_epi32(keep, iota);
            auto pack = [&](std::uint32_t* __restrict to, __m256i v) __attribute__((always_inline)) {
                _mm256_storeu_si256(reinterpret_cast<__m256i*>(to + c), _mm256_permutexvar_epi32(lanes, v));
            };
            pack(ci, _mm256_loadu_si256(reinterpret_cast<const __m256i*>(vi + k)));
            pack(cj, _mm256_loadu_si256(reinterpret_cast<const __m256i*>(vj + k)));
            pack(cs, _mm256_add_epi32(_mm256_set1_epi32(static_cast<int>(k)), iota));
            const __m512i shifts = _mm512_zextsi256_si512(lanes);
            _mm_storel_epi64(reinterpret_cast<__m128i*>(csx + c), _mm512_cvtepi32_epi8(_mm512_permutexvar_epi32(shifts, s8x)));
            _mm_storel_epi64(reinterpret_cast<__m128i*>(csy + c), _mm512_cvtepi32_epi8(_mm512_permutexvar_epi32(shifts, s8y)));
            c += static_cast<std::size_t>(__builtin_popcount(keep));
        }
    }
#endif
    std::uint32_t* __restrict cs = with_sources ? source.data() : nullptr;
    for (; k < pairs; ++k) {
        const double* ri = record_at(P, vi[k]);
        const double* rj = record_at(P, vj[k]);
        const double dx = ri[0] - rj[0] + vsx[k] * Lx;
        const double dy = ri[1] - rj[1] + vsy[k] * Ly;
        const double dz = ri[2] - rj[2];
        ci[c] = vi[k];
        cj[c] = vj[k];
        csx[c] = vsx[k];
        csy[c] = vsy[k];
        if (cs) cs[c] = static_cast<std::uint32_t>(k);
        c += (std::fma(dz, dz, std::fma(dy, dy, dx * dx)) < reach2) ? 1 : 0;
    }
    // Then every wall entry: the Verlet criterion keeps them exact.
    wall_begin = c;
    std::copy(verlet.wall_i.begin(), verlet.wall_i.end(), ci + c);
    std::copy(verlet.wall_j.begin(), verlet.wall_j.end(), cj + c);
    std::copy(verlet.wall_sx.begin(), verlet.wall_sx.end(), csx + c);
    std::copy(verlet.wall_sy.begin(), verlet.wall_sy.end(), csy + c);
    if (cs)
        for (std::size_t w = 0; w < walls; ++w) cs[c + w] = static_cast<std::uint32_t>(pairs + w);
    c += walls;
    size = c;
    ++builds;
}

}  // namespace vibroshear
