// atan2 as arithmetic and selects only, written once over lanes.h's value types, so that a
// loop over F64x2 takes two angles at a time with the same bits as one.
//
// std::atan2 is a library call that branches on its arguments' range: about 30 ns a call in
// WebAssembly (musl). One a frame is 3 ms of a 100 000-frame analysis. Two at a time here take
// about 16 ns each in WebAssembly; as a scalar call it is no faster than std::atan2 there (the
// two divisions dominate), and about half natively.
//
// The method is Moshier's Cephes atan (Cephes Math Library, atan.c): for t in [0, 0.66],
//   atan(t) = t + t z P(z) / Q(z),  z = t^2,
// a rational function of degree 4 / 5 with peak relative error 2.6e-18; t in (0.66, 1] is
// reduced by atan(t) = pi/4 + atan(u), u = (t - 1) / (t + 1), with pi/4's low part added after.
// arctan2(y, x) applies it to t = min(|x|, |y|) / max(|x|, |y|) (u = (mn - mx) / (mn + mx), one
// division either way) and folds the octant back: pi/2 - r when |y| > |x|, pi - r when x < 0,
// and y's sign, pi/2 and pi each taken in two parts (high + low). Within 2 ulp of std::atan2
// over every octant (tests/native/arctangent_test.cpp). At the zeros: arctan2(0, x) is 0 for
// x >= 0 (also for x = -0, where atan2 gives pi) and pi for x < 0, negated for y < 0 (a negative
// zero y counts as 0). One infinite argument gives atan2's value; two, or a NaN, give NaN.
#pragma once

#include "util/lanes.h"

namespace jointfit {

template <class V>
inline V arctan2(V y, V x) {
  using lanes::select;
  const auto b = [](double c) { return lanes::broadcast<V>(c); };
  constexpr double kPio2 = 1.57079632679489661923, kPi = 3.14159265358979323846;
  constexpr double kPio2Low = 6.123233995736765886130e-17;  // pi/2 - kPio2 (Cephes' MOREBITS)
  constexpr double kPiLow = 1.2246467991473531772e-16;      // pi - kPi
  const V ax = lanes::abs(x), ay = lanes::abs(y);
  const auto swap = lanes::greater(ay, ax);
  const V mx = select(swap, ay, ax), mn = select(swap, ax, ay);
  const auto big = lanes::greater(mn, b(0.66) * mx);  // t = mn / mx > 0.66: reduce
  const V num = select(big, mn - mx, mn);
  const V den = select(lanes::equal(mx, b(0.0)), b(1.0), select(big, mn + mx, mx));
  const V u = num / den, z = u * u;
  const V p = (((b(-8.750608600031904122785e-1) * z + b(-1.615753718733365076637e1)) * z +
                b(-7.500855792314704667340e1)) * z + b(-1.228866684490136173410e2)) * z +
              b(-6.485021904942025371773e1);
  const V q = ((((z + b(2.485846490142306297962e1)) * z + b(1.650270098316988542046e2)) * z +
                b(4.328810604912902668951e2)) * z + b(4.853903996359136964868e2)) * z +
              b(1.945506571482613964425e2);
  V r = u + u * z * (p / q);
  r = select(big, b(0.5 * kPio2) + (r + b(0.5 * kPio2Low)), r);  // atan(mn / mx)
  r = select(swap, (b(kPio2) - r) + b(kPio2Low), r);             // atan(|y| / |x|)
  r = select(lanes::less(x, b(0.0)), (b(kPi) - r) + b(kPiLow), r);
  return select(lanes::less(y, b(0.0)), -r, r);
}
/// The scalar call.
inline double arctan2(double y, double x) { return arctan2<double>(y, x); }

}  // namespace jointfit
