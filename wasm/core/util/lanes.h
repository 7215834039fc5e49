// Two doubles as one value, for loops that accumulate over samples two at a time: in
// WebAssembly the two lanes of a 128-bit SIMD register, natively two scalars. Every operation
// is the same IEEE operation in each lane (add, subtract, multiply, divide, square root, select),
// so a loop written once over F64x2 gives the same bits in both builds; the lanes are a loop's
// even and odd samples, added at the end (lane 0 + lane 1). Neither build contracts a * b + c
// into a fused multiply-add (WebAssembly SIMD has none; the native build targets plain x86-64).
// The same loop body is also called with plain doubles for an odd last sample (every function
// here has a scalar overload), so a body is written once. Where the odd sample goes is the
// loop's choice: after lane 0 + lane 1 (the axis fits), or into lane 0 before it (the pairs'
// passes, estimators/helical.cpp).
#pragma once

#ifdef __wasm_simd128__
#include <wasm_simd128.h>
#endif

namespace jointfit {
namespace lanes {

#ifdef __wasm_simd128__

struct F64x2 {
  v128_t v;
  static F64x2 splat(double x) { return {wasm_f64x2_splat(x)}; }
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
/// m ? a : b, lane by lane.
inline F64x2 select(Mask2 m, F64x2 a, F64x2 b) { return {wasm_v128_bitselect(a.v, b.v, m.v)}; }

#else

struct F64x2 {
  double l[2];
  static F64x2 splat(double x) { return {{x, x}}; }
  static F64x2 load(const double* p) { return {{p[0], p[1]}}; }
  void store(double* p) const { p[0] = l[0]; p[1] = l[1]; }
  double lane0() const { return l[0]; }
  double lane1() const { return l[1]; }
};
struct Mask2 {
  bool l[2];
};
inline F64x2 operator+(F64x2 a, F64x2 b) { return {{a.l[0] + b.l[0], a.l[1] + b.l[1]}}; }
inline F64x2 operator-(F64x2 a, F64x2 b) { return {{a.l[0] - b.l[0], a.l[1] - b.l[1]}}; }
inline F64x2 operator*(F64x2 a, F64x2 b) { return {{a.l[0] * b.l[0], a.l[1] * b.l[1]}}; }
inline F64x2 operator/(F64x2 a, F64x2 b) { return {{a.l[0] / b.l[0], a.l[1] / b.l[1]}}; }
inline F64x2 operator-(F64x2 a) { return {{-a.l[0], -a.l[1]}}; }
inline F64x2 sqrt(F64x2 a) { return {{__builtin_sqrt(a.l[0]), __builtin_sqrt(a.l[1])}}; }
inline F64x2 abs(F64x2 a) { return {{__builtin_fabs(a.l[0]), __builtin_fabs(a.l[1])}}; }
inline F64x2 min(F64x2 a, F64x2 b) { return {{b.l[0] < a.l[0] ? b.l[0] : a.l[0], b.l[1] < a.l[1] ? b.l[1] : a.l[1]}}; }
inline F64x2 max(F64x2 a, F64x2 b) { return {{a.l[0] < b.l[0] ? b.l[0] : a.l[0], a.l[1] < b.l[1] ? b.l[1] : a.l[1]}}; }
inline Mask2 greater(F64x2 a, F64x2 b) { return {{a.l[0] > b.l[0], a.l[1] > b.l[1]}}; }
inline Mask2 less(F64x2 a, F64x2 b) { return {{a.l[0] < b.l[0], a.l[1] < b.l[1]}}; }
inline Mask2 lessEqual(F64x2 a, F64x2 b) { return {{a.l[0] <= b.l[0], a.l[1] <= b.l[1]}}; }
inline F64x2 select(Mask2 m, F64x2 a, F64x2 b) { return {{m.l[0] ? a.l[0] : b.l[0], m.l[1] ? a.l[1] : b.l[1]}}; }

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
inline double select(bool m, double a, double b) { return m ? a : b; }
inline double total(double a) { return a; }

}  // namespace lanes
}  // namespace jointfit
