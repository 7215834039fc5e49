// Two doubles as one value, for loops that accumulate over samples two at a time: in
// WebAssembly the two lanes of a 128-bit SIMD register, natively the compiler's two-double
// vector (SSE2 on x86-64). Every operation is the same IEEE operation in each lane (add,
// subtract, multiply, divide, square root, select),
// so a loop written once over F64x2 gives the same bits in both builds; the lanes are a loop's
// even and odd samples, added at the end (lane 0 + lane 1). Neither build contracts a * b + c
// into a fused multiply-add (WebAssembly SIMD has none; the native build targets plain x86-64).
// The same loop body is also called with plain doubles for an odd last sample (every function
// here has a scalar overload), so a body is written once. Where the odd sample goes is the
// loop's choice: after lane 0 + lane 1 (the axis fits), or into lane 0 before it (the pairs'
// passes, estimators/helical.cpp). Beside the doubles, two helpers work on eight 16-bit indices
// (storeIndices, anyWithin: the histogram passes of helical.cpp), in wasm SIMD, SSE2, or one at a
// time, with the same results.
#pragma once
#include <cstdint>

#ifdef __wasm_simd128__
#include <wasm_simd128.h>
#elif defined(__SSE2__)
#include <emmintrin.h>
#endif

namespace jointfit {
namespace lanes {

#ifdef __wasm_simd128__

struct F64x2 {
  v128_t v;
  static F64x2 splat(double x) { return {wasm_f64x2_splat(x)}; }
  /// a in lane 0, b in lane 1.
  static F64x2 of(double a, double b) { return {wasm_f64x2_make(a, b)}; }
  static F64x2 load(const double* p) { return {wasm_v128_load(p)}; }
  void store(double* p) const { wasm_v128_store(p, v); }
  double lane0() const { return wasm_f64x2_extract_lane(v, 0); }
  double lane1() const { return wasm_f64x2_extract_lane(v, 1); }
};
struct Mask2 {
  v128_t v;
};
inline F64x2 operator+(F64x2 a, F64x2 b) { return {wasm_f64x2_add(a.v, b.v)}; }
inline F64x2 operator-(F64x2 a, F64x2 b) { return {wasm_f64x2_sub(a.v, b.v)}; }
inline F64x2 operator*(F64x2 a, F64x2 b) { return {wasm_f64x2_mul(a.v, b.v)}; }
inline F64x2 operator/(F64x2 a, F64x2 b) { return {wasm_f64x2_div(a.v, b.v)}; }
inline F64x2 operator-(F64x2 a) { return {wasm_f64x2_neg(a.v)}; }
inline F64x2 sqrt(F64x2 a) { return {wasm_f64x2_sqrt(a.v)}; }
inline F64x2 abs(F64x2 a) { return {wasm_f64x2_abs(a.v)}; }
/// b < a ? b : a and a < b ? b : a, lane by lane: std::min(a, b) and std::max(a, b).
inline F64x2 min(F64x2 a, F64x2 b) { return {wasm_f64x2_pmin(a.v, b.v)}; }
inline F64x2 max(F64x2 a, F64x2 b) { return {wasm_f64x2_pmax(a.v, b.v)}; }
inline Mask2 greater(F64x2 a, F64x2 b) { return {wasm_f64x2_gt(a.v, b.v)}; }
inline Mask2 less(F64x2 a, F64x2 b) { return {wasm_f64x2_lt(a.v, b.v)}; }
inline Mask2 lessEqual(F64x2 a, F64x2 b) { return {wasm_f64x2_le(a.v, b.v)}; }
inline Mask2 equal(F64x2 a, F64x2 b) { return {wasm_f64x2_eq(a.v, b.v)}; }
inline Mask2 notEqual(F64x2 a, F64x2 b) { return {wasm_f64x2_ne(a.v, b.v)}; }
/// a and b, a and not b, lane by lane; whether any lane is true.
inline Mask2 both(Mask2 a, Mask2 b) { return {wasm_v128_and(a.v, b.v)}; }
inline Mask2 butNot(Mask2 a, Mask2 b) { return {wasm_v128_andnot(a.v, b.v)}; }
inline bool any(Mask2 m) { return wasm_v128_any_true(m.v); }
/// Lane 0's and lane 1's truth.
inline bool lane0(Mask2 m) { return wasm_i64x2_extract_lane(m.v, 0) != 0; }
inline bool lane1(Mask2 m) { return wasm_i64x2_extract_lane(m.v, 1) != 0; }
/// m ? a : b, lane by lane.
inline F64x2 select(Mask2 m, F64x2 a, F64x2 b) { return {wasm_v128_bitselect(a.v, b.v, m.v)}; }

/// The eight lanes of a, b, c, d (in that order), each a whole number in [0, 32767], stored as
/// 16-bit indices at p (truncated: what static_cast<std::uint16_t> gives for such a value).
inline void storeIndices(std::uint16_t* p, F64x2 a, F64x2 b, F64x2 c, F64x2 d) {
  const v128_t lo = wasm_i32x4_shuffle(wasm_i32x4_trunc_sat_f64x2_zero(a.v), wasm_i32x4_trunc_sat_f64x2_zero(b.v), 0, 1, 4, 5);
  const v128_t hi = wasm_i32x4_shuffle(wasm_i32x4_trunc_sat_f64x2_zero(c.v), wasm_i32x4_trunc_sat_f64x2_zero(d.v), 0, 1, 4, 5);
  wasm_v128_store(p, wasm_u16x8_narrow_i32x4(lo, hi));
}
/// Whether any of the eight 16-bit indices at p is within [first, first + span] (p[j] - first
/// <= span as 16-bit unsigned numbers).
inline bool anyWithin(const std::uint16_t* p, unsigned first, unsigned span) {
  const v128_t d = wasm_i16x8_sub(wasm_v128_load(p), wasm_i16x8_splat(static_cast<std::int16_t>(first)));
  return wasm_v128_any_true(wasm_u16x8_le(d, wasm_i16x8_splat(static_cast<std::int16_t>(span))));
}

#else

// Natively, the compiler's two-double vector type (GCC and Clang vector extensions): SSE2 on
// x86-64, NEON on AArch64, two scalars elsewhere; each lane is the plain IEEE operation.
typedef double V2d __attribute__((vector_size(16)));
typedef long long V2i __attribute__((vector_size(16)));

struct F64x2 {
  V2d v;
  static F64x2 splat(double x) { return {V2d{x, x}}; }
  /// a in lane 0, b in lane 1.
  static F64x2 of(double a, double b) { return {V2d{a, b}}; }
  static F64x2 load(const double* p) {
    F64x2 r;
    __builtin_memcpy(&r.v, p, sizeof r.v);
    return r;
  }
  void store(double* p) const { __builtin_memcpy(p, &v, sizeof v); }
  double lane0() const { return v[0]; }
  double lane1() const { return v[1]; }
};
struct Mask2 {
  V2i v;  // all ones where true
};
inline F64x2 operator+(F64x2 a, F64x2 b) { return {a.v + b.v}; }
inline F64x2 operator-(F64x2 a, F64x2 b) { return {a.v - b.v}; }
inline F64x2 operator*(F64x2 a, F64x2 b) { return {a.v * b.v}; }
inline F64x2 operator/(F64x2 a, F64x2 b) { return {a.v / b.v}; }
inline F64x2 operator-(F64x2 a) { return {-a.v}; }
inline F64x2 sqrt(F64x2 a) { return {V2d{__builtin_sqrt(a.v[0]), __builtin_sqrt(a.v[1])}}; }
/// The lanes' bits as integers and back (bit operations on doubles).
inline V2i bitsOf(V2d x) {
  V2i r;
  __builtin_memcpy(&r, &x, sizeof r);
  return r;
}
inline F64x2 fromBits(V2i x) {
  F64x2 r;
  __builtin_memcpy(&r.v, &x, sizeof x);
  return r;
}
/// m ? a : b, lane by lane.
inline F64x2 select(Mask2 m, F64x2 a, F64x2 b) { return fromBits((m.v & bitsOf(a.v)) | (~m.v & bitsOf(b.v))); }
inline F64x2 abs(F64x2 a) { return fromBits(bitsOf(a.v) & V2i{0x7fffffffffffffffLL, 0x7fffffffffffffffLL}); }
inline Mask2 greater(F64x2 a, F64x2 b) { return {(V2i)(a.v > b.v)}; }
inline Mask2 less(F64x2 a, F64x2 b) { return {(V2i)(a.v < b.v)}; }
inline Mask2 lessEqual(F64x2 a, F64x2 b) { return {(V2i)(a.v <= b.v)}; }
inline Mask2 equal(F64x2 a, F64x2 b) { return {(V2i)(a.v == b.v)}; }
inline Mask2 notEqual(F64x2 a, F64x2 b) { return {(V2i)(a.v != b.v)}; }
/// a and b, a and not b, lane by lane; whether any lane is true.
inline Mask2 both(Mask2 a, Mask2 b) { return {a.v & b.v}; }
inline Mask2 butNot(Mask2 a, Mask2 b) { return {a.v & ~b.v}; }
inline bool any(Mask2 m) { return (m.v[0] | m.v[1]) != 0; }
/// Lane 0's and lane 1's truth.
inline bool lane0(Mask2 m) { return m.v[0] != 0; }
inline bool lane1(Mask2 m) { return m.v[1] != 0; }
/// b < a ? b : a and a < b ? b : a, lane by lane: std::min(a, b) and std::max(a, b).
inline F64x2 min(F64x2 a, F64x2 b) { return select(less(b, a), b, a); }
inline F64x2 max(F64x2 a, F64x2 b) { return select(less(a, b), b, a); }

/// As in the wasm build (above): SSE2 where the compiler targets it, else one lane at a time.
/// (A scalar float-to-integer conversion per lane made these passes several times slower.)
#ifdef __SSE2__
inline __m128i truncated(F64x2 a) {
  __m128d x;
  __builtin_memcpy(&x, &a.v, sizeof x);
  return _mm_cvttpd_epi32(x);
}
inline void storeIndices(std::uint16_t* p, F64x2 a, F64x2 b, F64x2 c, F64x2 d) {
  const __m128i lo = _mm_unpacklo_epi64(truncated(a), truncated(b)), hi = _mm_unpacklo_epi64(truncated(c), truncated(d));
  _mm_storeu_si128(reinterpret_cast<__m128i*>(p), _mm_packs_epi32(lo, hi));  // (signed pack: values < 32768)
}
inline bool anyWithin(const std::uint16_t* p, unsigned first, unsigned span) {
  // SSE2 has no unsigned 16-bit comparison: d <= span exactly when d - span saturates to 0.
  const __m128i d = _mm_sub_epi16(_mm_loadu_si128(reinterpret_cast<const __m128i*>(p)),
                                  _mm_set1_epi16(static_cast<short>(first)));
  const __m128i over = _mm_subs_epu16(d, _mm_set1_epi16(static_cast<short>(span)));
  return _mm_movemask_epi8(_mm_cmpeq_epi16(over, _mm_setzero_si128())) != 0;
}
#else
inline void storeIndices(std::uint16_t* p, F64x2 a, F64x2 b, F64x2 c, F64x2 d) {
  const F64x2 all[4] = {a, b, c, d};
  for (int i = 0; i < 4; ++i) {
    p[2 * i] = static_cast<std::uint16_t>(all[i].v[0]);
    p[2 * i + 1] = static_cast<std::uint16_t>(all[i].v[1]);
  }
}
inline bool anyWithin(const std::uint16_t* p, unsigned first, unsigned span) {
  bool hit = false;
  for (int j = 0; j < 8; ++j) hit |= static_cast<std::uint16_t>(p[j] - first) <= span;
  return hit;
}
#endif

#endif

inline F64x2& operator+=(F64x2& a, F64x2 b) { return a = a + b; }
/// Lane 0 + lane 1: the even and odd samples' sums, added.
inline double total(F64x2 a) { return a.lane0() + a.lane1(); }

/// x in every lane (a body's constants, written once for both value types).
template <class V>
V broadcast(double x);
template <>
inline F64x2 broadcast<F64x2>(double x) { return F64x2::splat(x); }
template <>
inline double broadcast<double>(double x) { return x; }

// The scalar overloads, for a body called with one sample.
inline double sqrt(double a) { return __builtin_sqrt(a); }
inline double abs(double a) { return __builtin_fabs(a); }
inline double min(double a, double b) { return b < a ? b : a; }
inline double max(double a, double b) { return a < b ? b : a; }
inline bool greater(double a, double b) { return a > b; }
inline bool less(double a, double b) { return a < b; }
inline bool lessEqual(double a, double b) { return a <= b; }
inline bool equal(double a, double b) { return a == b; }
inline bool notEqual(double a, double b) { return a != b; }
inline bool both(bool a, bool b) { return a && b; }
inline bool butNot(bool a, bool b) { return a && !b; }
inline bool any(bool m) { return m; }
inline double select(bool m, double a, double b) { return m ? a : b; }
inline double total(double a) { return a; }

}  // namespace lanes
}  // namespace jointfit
