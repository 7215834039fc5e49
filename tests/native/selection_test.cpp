// util/selection.h: the sampled selection gives exactly std::nth_element's value, for every kind
// of array the per-frame medians meet and for orders built to defeat its sample.
#include "util/selection.h"
#include "util/statistics.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "util/rng.h"

using namespace jointfit;

namespace {

double reference(std::vector<double> v, std::size_t k) {
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(k), v.end());
  return v[k];
}

void expectEveryRankChecked(const std::vector<double>& v, std::size_t step) {
  std::vector<double> scratch;
  for (std::size_t k = 0; k < v.size(); k += step)
    ASSERT_EQ(kthSmallest(v.data(), v.size(), k, scratch), reference(v, k)) << "rank " << k << " of " << v.size();
  ASSERT_EQ(kthSmallest(v.data(), v.size(), v.size() - 1, scratch), reference(v, v.size() - 1));
}

}  // namespace

TEST(Selection, EqualsNthElementOnRandomSortedAndTiedValues) {
  Rng rng(7);
  for (const std::size_t n : {1u, 2u, 3u, 4096u, 4097u, 10000u, 100001u}) {
    std::vector<double> v(n);
    for (double& x : v) x = rng.normal();
    expectEveryRankChecked(v, std::max<std::size_t>(1, n / 97));
    std::sort(v.begin(), v.end());  // a trend over the frames
    expectEveryRankChecked(v, std::max<std::size_t>(1, n / 89));
    std::reverse(v.begin(), v.end());
    expectEveryRankChecked(v, std::max<std::size_t>(1, n / 83));
    for (double& x : v) x = std::floor(rng.uniform() * 5.0);  // five values, many ties
    expectEveryRankChecked(v, std::max<std::size_t>(1, n / 79));
    std::fill(v.begin(), v.end(), 2.5);
    expectEveryRankChecked(v, std::max<std::size_t>(1, n / 7));
  }
}

TEST(Selection, AnOrderThatDefeatsTheSampleStillGivesTheExactValue) {
  // The sampled positions hold the largest values, so the bracket misses the median's rank and
  // the whole array is selected: the answer must not change.
  const std::size_t n = 50000, sample = 1024;
  std::vector<double> v(n);
  for (std::size_t i = 0; i < n; ++i) v[i] = static_cast<double>(i % 1000);
  for (std::size_t i = 0; i < sample; ++i) v[i * (n - 1) / (sample - 1)] = 1e6 + static_cast<double>(i);
  std::vector<double> scratch;
  EXPECT_EQ(kthSmallest(v.data(), n, n / 2, scratch), reference(v, n / 2));
  EXPECT_EQ(kthSmallest(v.data(), n, n / 3, scratch), reference(v, n / 3));
  EXPECT_EQ(upperMedian(v, scratch), reference(v, n / 2));
  // The input is left as it was.
  EXPECT_EQ(v[0], 1e6);
  EXPECT_EQ(v[1], 1.0);
}

TEST(Selection, UpperMedianOfNothingIsZeroAndOfTwoIsTheLarger) {
  std::vector<double> scratch;
  EXPECT_EQ(upperMedian({}, scratch), 0.0);
  EXPECT_EQ(upperMedian({3.0, 1.0}, scratch), 3.0);
  EXPECT_EQ(upperMedian({3.0, 1.0, 2.0}, scratch), 2.0);
}
