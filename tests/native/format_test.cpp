// util/format.h: printf into a string of any length, one number by one conversion, and the
// segment suggestion's rounding to fixed decimals.
#include "util/format.h"

#include <gtest/gtest.h>

#include <limits>
#include <string>

using namespace jointfit;

TEST(Format, PrintsAnyLength) {
  EXPECT_EQ(format("%d mm, %s", 12, "ok"), "12 mm, ok");
  const std::string long600(600, 'x');
  EXPECT_EQ(format("%s!", long600.c_str()), long600 + "!");
}

TEST(Format, OneNumber) {
  EXPECT_EQ(formatNumber("%.2f", 0.125), "0.12");  // the binary value of 0.125 is exact: ties to even
  EXPECT_EQ(formatNumber("%.3g", 12345.0), "1.23e+04");
  EXPECT_EQ(formatNumber("%.17g", 0.1), "0.10000000000000001");
  EXPECT_EQ(formatNumber("%.0f", 3), "3");  // an integer argument is converted to double
}

TEST(Format, RoundedDecimalsRoundHalfAwayFromZero) {
  EXPECT_EQ(roundedDecimals(0.25), "0.3");
  EXPECT_EQ(roundedDecimals(-0.25), "-0.3");
  EXPECT_EQ(roundedDecimals(2.0, 0), "2");
  EXPECT_EQ(roundedDecimals(1.005, 2), "1.00");  // 1.005 is 1.00499... in binary, scaled 100.49999...
  EXPECT_EQ(roundedDecimals(3.14159, 3), "3.142");
  EXPECT_EQ(roundedDecimals(std::numeric_limits<double>::quiet_NaN()), "n/a");
}
