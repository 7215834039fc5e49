// util/arctangent.h: arctan2 against std::atan2 over every octant and across magnitudes, its
// values at the zeros and infinities, and the same bits in lanes as one at a time.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <limits>

#include "util/arctangent.h"
#include "util/rng.h"

using jointfit::arctan2;
using jointfit::lanes::F64x2;

namespace {

// Distance in units in the last place, across zero too (the doubles' bit patterns in order).
std::int64_t ulpDistance(double a, double b) {
  auto ordered = [](double x) {
    std::int64_t i;
    std::memcpy(&i, &x, sizeof i);
    return i < 0 ? std::numeric_limits<std::int64_t>::min() - i : i;
  };
  const std::int64_t d = ordered(a) - ordered(b);
  return d < 0 ? -d : d;
}

bool sameBits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

}  // namespace

TEST(Arctangent, IsWithinTwoUlpOfAtan2InEveryOctantAndAtEveryScale) {
  jointfit::Rng rng(7);
  std::int64_t worst = 0;
  int octantsSeen[8] = {};
  for (int k = 0; k < 400000; ++k) {
    double y = rng.uniform(-1.0, 1.0), x = rng.uniform(-1.0, 1.0);
    // Ratios from 1e-300 to 1e300 (the reductions' ends), near the 0.66 switch, and on the diagonal.
    switch (k % 5) {
      case 1: y = std::ldexp(y, -static_cast<int>(rng.below(1000))); break;
      case 2: x = std::ldexp(x, -static_cast<int>(rng.below(1000))); break;
      case 3: y = std::copysign(std::abs(x) * (0.66 + rng.uniform(-1e-6, 1e-6)), y); break;
      case 4: y = std::copysign(std::abs(x) * (1.0 + rng.uniform(-1e-9, 1e-9)), y); break;
      default: break;
    }
    worst = std::max(worst, ulpDistance(arctan2(y, x), std::atan2(y, x)));
    octantsSeen[(y < 0) * 4 + (x < 0) * 2 + (std::abs(y) > std::abs(x))]++;
  }
  EXPECT_LE(worst, 2);
  for (int o = 0; o < 8; ++o) EXPECT_GT(octantsSeen[o], 1000) << "octant " << o;
}

TEST(Arctangent, GivesTheDocumentedValuesAtZerosAndInfinities) {
  const double inf = std::numeric_limits<double>::infinity(), pi = std::acos(-1.0);
  EXPECT_EQ(arctan2(0.0, 1.0), 0.0);
  EXPECT_EQ(arctan2(0.0, 0.0), 0.0);
  EXPECT_EQ(arctan2(0.0, -0.0), 0.0);  // atan2 gives pi here
  EXPECT_EQ(arctan2(0.0, -2.0), pi);
  EXPECT_EQ(arctan2(-1e-300, -2.0), -pi);
  EXPECT_EQ(arctan2(3.0, 0.0), pi / 2);
  EXPECT_EQ(arctan2(-3.0, 0.0), -pi / 2);
  EXPECT_EQ(arctan2(1.0, inf), 0.0);
  EXPECT_EQ(arctan2(inf, 1.0), pi / 2);
  EXPECT_EQ(arctan2(1.0, -inf), pi);
  EXPECT_TRUE(std::isnan(arctan2(inf, inf)));
  EXPECT_TRUE(std::isnan(arctan2(std::nan(""), 1.0)));
  EXPECT_TRUE(std::isnan(arctan2(1.0, std::nan(""))));
}

TEST(Arctangent, TwoAtATimeGiveTheBitsOfOneAtATime) {
  jointfit::Rng rng(11);
  for (int k = 0; k < 20000; ++k) {
    const double y[2] = {rng.uniform(-2.0, 2.0), std::ldexp(rng.uniform(-1.0, 1.0), -static_cast<int>(rng.below(60)))};
    const double x[2] = {rng.uniform(-2.0, 2.0), rng.uniform(-1.0, 1.0)};
    const F64x2 r = arctan2(F64x2::load(y), F64x2::load(x));
    ASSERT_TRUE(sameBits(r.lane0(), arctan2(y[0], x[0])));
    ASSERT_TRUE(sameBits(r.lane1(), arctan2(y[1], x[1])));
  }
}
