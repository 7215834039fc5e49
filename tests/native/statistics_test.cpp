// util/statistics.h: the interpolated quantile (Hyndman & Fan's definition 7), the upper median,
// and the mean with the sample standard deviation.
#include "util/statistics.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

using namespace jointfit;

TEST(Statistics, InterpolatedQuantileIsDefinitionSeven) {
  const std::vector<double> v = {4.0, 1.0, 3.0, 2.0};
  EXPECT_EQ(interpolatedQuantile(v, 0.0), 1.0);
  EXPECT_EQ(interpolatedQuantile(v, 0.5), 2.5);
  EXPECT_EQ(interpolatedQuantile(v, 1.0), 4.0);
  EXPECT_DOUBLE_EQ(interpolatedQuantile(v, 0.95), 3.85);  // position 2.85
  EXPECT_EQ(interpolatedQuantile({}, 0.5), 0.0);
}

TEST(Statistics, TheTwoMediansDifferForAnEvenCount) {
  const std::vector<double> v = {4.0, 1.0, 3.0, 2.0};
  EXPECT_EQ(upperMedian(v), 3.0);
  EXPECT_EQ(interpolatedQuantile(v, 0.5), 2.5);
  EXPECT_EQ(upperMedian({5.0, 1.0, 3.0}), 3.0);
  EXPECT_EQ(upperMedian(std::vector<double>{}), 0.0);
}

TEST(Statistics, MeanAndSampleSd) {
  double mean = -1, sd = -1;
  meanAndSampleSd({2.0, 4.0, 4.0, 4.0, 5.0, 5.0, 7.0, 9.0}, mean, sd);
  EXPECT_EQ(mean, 5.0);
  EXPECT_DOUBLE_EQ(sd, std::sqrt(32.0 / 7.0));
  meanAndSampleSd({3.0}, mean, sd);
  EXPECT_EQ(mean, 3.0);
  EXPECT_EQ(sd, 0.0);
  meanAndSampleSd({}, mean, sd);
  EXPECT_EQ(mean, 0.0);
  EXPECT_EQ(sd, 0.0);
}
