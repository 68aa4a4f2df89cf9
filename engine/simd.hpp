// The arithmetic the force kernels need, for one double and for 4 and 8 doubles in a
// register, behind one interface, so that the contact law and the pair geometry are
// written once (contact_law.hpp, System::compute_forces) and evaluated at any width.
// Each Ops type is an empty value with member functions on its vector type V.
#pragma once

#include <algorithm>
#include <cmath>

#if defined(__AVX2__)
#include <immintrin.h>
#endif

namespace vibroshear::simd {

// 1/sqrt(x) to within an ulp (measured: 1.4e-16 relative over x in [0.25, 4]) from an
// estimate y good to 14 bits and one correction of fourth order in e = 1 - x y^2:
//   1/sqrt(x) = y (1 - e)^(-1/2) = y (1 + e/2 + 3e^2/8 + 5e^3/16 + 35e^4/128 + ...).
// (sqrt and div would load the divider, the force pass's bottleneck; two Newton steps
// are a longer chain, and less accurate, 2.7e-16.)
template <class Ops, class V>
inline V refine_rsqrt(const Ops& o, V x, V y) {
    const V e = o.fnmadd(o.mul(x, y), y, o.set1(1.0));
    V p = o.fmadd(e, o.set1(35.0 / 128.0), o.set1(5.0 / 16.0));
    p = o.fmadd(e, p, o.set1(3.0 / 8.0));
    p = o.fmadd(e, p, o.set1(0.5));
    return o.fmadd(y, o.mul(e, p), y);
}

// The same value, hidden from the optimiser: an expression computed from opaque(x) shares
// no subexpression with one computed from x. What the energy account computes again of
// a force (its dashpot's part) goes through it, so that the force itself is compiled,
// contracted into multiply-adds and rounded exactly as without the account.
template <class V>
inline V opaque(V v) {
    if constexpr (sizeof(V) == 64) asm("" : "+v"(v));
    else asm("" : "+x"(v));
    return v;
}

struct Scalar {
    using V = double;
    static V set1(double a) { return a; }
    static V add(V a, V b) { return a + b; }
    static V sub(V a, V b) { return a - b; }
    static V mul(V a, V b) { return a * b; }
    static V max(V a, V b) { return a > b ? a : b; }
    static V fmadd(V a, V b, V c) { return std::fma(a, b, c); }
    static V fnmadd(V a, V b, V c) { return std::fma(-a, b, c); }
    static V rsqrt(V a) { return 1.0 / std::sqrt(a); }
    static V sqrt(V a) { return std::sqrt(a); }
};

#if defined(__AVX2__)
struct Avx2 {
    using V = __m256d;
    static V set1(double a) { return _mm256_set1_pd(a); }
    static V add(V a, V b) { return _mm256_add_pd(a, b); }
    static V sub(V a, V b) { return _mm256_sub_pd(a, b); }
    static V mul(V a, V b) { return _mm256_mul_pd(a, b); }
    static V max(V a, V b) { return _mm256_max_pd(a, b); }
    static V fmadd(V a, V b, V c) { return _mm256_fmadd_pd(a, b, c); }
    static V fnmadd(V a, V b, V c) { return _mm256_fnmadd_pd(a, b, c); }
    static V sqrt(V a) { return _mm256_sqrt_pd(a); }
#if defined(__AVX512VL__)
    static V rsqrt(V a) { return refine_rsqrt(Avx2{}, a, _mm256_rsqrt14_pd(a)); }
#else
    static V rsqrt(V a) { return _mm256_div_pd(_mm256_set1_pd(1.0), _mm256_sqrt_pd(a)); }
#endif
};
#endif

#if defined(__AVX512F__)
struct Avx512 {
    using V = __m512d;
    static V set1(double a) { return _mm512_set1_pd(a); }
    static V add(V a, V b) { return _mm512_add_pd(a, b); }
    static V sub(V a, V b) { return _mm512_sub_pd(a, b); }
    static V mul(V a, V b) { return _mm512_mul_pd(a, b); }
    static V max(V a, V b) { return _mm512_max_pd(a, b); }
    static V fmadd(V a, V b, V c) { return _mm512_fmadd_pd(a, b, c); }
    static V fnmadd(V a, V b, V c) { return _mm512_fnmadd_pd(a, b, c); }
    static V sqrt(V a) { return _mm512_sqrt_pd(a); }
    static V rsqrt(V a) { return refine_rsqrt(Avx512{}, a, _mm512_rsqrt14_pd(a)); }
};
#endif

}  // namespace vibroshear::simd
