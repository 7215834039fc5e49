// util/lanes.h: every F64x2 operation is the scalar operation in each lane, with the scalar
// overloads' (and std::min/std::max's) choices on ties, signed zeros and NaN, so that a loop body
// written once gives the same bits on two samples and on one. (The wasm build's lanes are checked
// against the native build through the reproduction CSVs, tests/js/cli.test.js.)
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <vector>

#include "util/lanes.h"

using jointfit::lanes::F64x2;
namespace lanes = jointfit::lanes;

namespace {

bool sameBits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

const std::vector<double>& awkward() {
  static const std::vector<double> v = {0.0, -0.0, 1.0, -1.0, 1e-300, -2.5, 3.0, std::numeric_limits<double>::infinity(),
                                        -std::numeric_limits<double>::infinity(), std::numeric_limits<double>::quiet_NaN()};
  return v;
}

}  // namespace

TEST(Lanes, EachOperationIsTheScalarOperationInEachLane) {
  for (double a0 : awkward())
    for (double a1 : awkward())
      for (double b0 : awkward()) {
        const double b1 = -b0;
        const double pa[2] = {a0, a1}, pb[2] = {b0, b1};
        const F64x2 a = F64x2::load(pa), b = F64x2::load(pb);
        const F64x2 got[] = {a + b, a - b, a * b, a / b, -a, lanes::sqrt(a), lanes::abs(a), lanes::min(a, b), lanes::max(a, b),
                             lanes::select(lanes::greater(a, b), a, b), lanes::select(lanes::less(a, b), a, b),
                             lanes::select(lanes::lessEqual(a, b), a, b)};
        for (int l = 0; l < 2; ++l) {
          const double x = pa[l], y = pb[l];
          const double want[] = {x + y, x - y, x * y, x / y, -x, std::sqrt(x), std::fabs(x), lanes::min(x, y), lanes::max(x, y),
                                 x > y ? x : y, x < y ? x : y, x <= y ? x : y};
          for (std::size_t k = 0; k < sizeof want / sizeof want[0]; ++k) {
            const double g = l == 0 ? got[k].lane0() : got[k].lane1();
            EXPECT_TRUE(sameBits(g, want[k]) || (std::isnan(g) && std::isnan(want[k])))
                << "operation " << k << " lane " << l << " on " << x << ", " << y << ": " << g << " vs " << want[k];
          }
        }
      }
}

TEST(Lanes, MinAndMaxChooseAsStdMinAndStdMax) {
  // std::min(a, b) = b < a ? b : a, std::max(a, b) = a < b ? b : a: on ties and signed zeros the
  // first argument, and a NaN in b never wins (the running minimum of sumAndRange keeps its value).
  for (double a : awkward())
    for (double b : awkward()) {
      const double m = lanes::min(a, b), M = lanes::max(a, b);
      const double sm = std::min(a, b), sM = std::max(a, b);
      EXPECT_TRUE(sameBits(m, sm) || (std::isnan(m) && std::isnan(sm))) << a << ", " << b;
      EXPECT_TRUE(sameBits(M, sM) || (std::isnan(M) && std::isnan(sM))) << a << ", " << b;
    }
  EXPECT_TRUE(sameBits(lanes::min(0.0, -0.0), 0.0));
  EXPECT_TRUE(sameBits(lanes::max(-0.0, 0.0), -0.0));
  EXPECT_EQ(lanes::min(1.0, std::numeric_limits<double>::quiet_NaN()), 1.0);
}

TEST(Lanes, TotalAddsLaneZeroAndLaneOne) {
  // Even and odd samples summed apart, then added: not the left-to-right sum.
  const double v[4] = {1e16, 1.0, -1e16, 1.0};
  F64x2 s = F64x2::splat(0.0);
  s += F64x2::load(v);
  s += F64x2::load(v + 2);
  EXPECT_EQ(s.lane0(), 0.0);
  EXPECT_EQ(s.lane1(), 2.0);
  EXPECT_EQ(lanes::total(s), 2.0);
  EXPECT_EQ(((v[0] + v[1]) + v[2]) + v[3], 1.0);  // (what one accumulator would give)
  EXPECT_EQ(lanes::broadcast<double>(2.5), 2.5);
  EXPECT_EQ(lanes::broadcast<F64x2>(2.5).lane1(), 2.5);
}

TEST(Lanes, MasksCombineLaneByLane) {
  // notEqual is the scalar !=, equal the scalar ==, both is and, butNot is "and not", any is
  // "either lane", lane0 and lane1 each lane's truth: each checked on every pair of awkward values in both lanes (NaN != NaN is
  // true and NaN == NaN false, as for doubles).
  for (double a0 : awkward())
    for (double a1 : awkward())
      for (double b0 : awkward()) {
        const double pa[2] = {a0, a1}, pb[2] = {b0, -b0};
        const F64x2 a = F64x2::load(pa), b = F64x2::load(pb), one = F64x2::splat(1.0), zero = F64x2::splat(0.0);
        const lanes::Mask2 ne = lanes::notEqual(a, b), lt = lanes::less(a, b);
        const F64x2 got[] = {lanes::select(ne, one, zero), lanes::select(lanes::both(ne, lt), one, zero),
                             lanes::select(lanes::butNot(ne, lt), one, zero),
                             lanes::select(lanes::equal(a, b), one, zero)};
        bool anyWant = false;
        for (int l = 0; l < 2; ++l) {
          const double x = pa[l], y = pb[l];
          const double want[] = {x != y ? 1.0 : 0.0, (x != y && x < y) ? 1.0 : 0.0, (x != y && !(x < y)) ? 1.0 : 0.0,
                                 x == y ? 1.0 : 0.0};
          anyWant |= x != y;
          for (int k = 0; k < 4; ++k) EXPECT_EQ(l == 0 ? got[k].lane0() : got[k].lane1(), want[k]) << k << " lane " << l << " on " << x << ", " << y;
        }
        EXPECT_EQ(lanes::any(ne), anyWant) << a0 << ", " << a1 << ", " << b0;
        EXPECT_EQ(lanes::lane0(ne), pa[0] != pb[0]) << a0 << ", " << b0;
        EXPECT_EQ(lanes::lane1(lt), pa[1] < pb[1]) << a1 << ", " << -b0;
      }
}

TEST(Lanes, OfPutsItsFirstValueInLaneZeroAndItsSecondInLaneOne) {
  for (double a : awkward())
    for (double b : awkward()) {
      const F64x2 x = F64x2::of(a, b);
      EXPECT_TRUE(sameBits(x.lane0(), a) || (std::isnan(a) && std::isnan(x.lane0()))) << a << ", " << b;
      EXPECT_TRUE(sameBits(x.lane1(), b) || (std::isnan(b) && std::isnan(x.lane1()))) << a << ", " << b;
    }
}
