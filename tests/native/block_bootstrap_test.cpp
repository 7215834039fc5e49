// The block bootstrap: its automatic block length (Politis & White 2004) and its coverage on
// autocorrelated noise, against the frame-wise bootstrap.
#include <gtest/gtest.h>

#include <cstdio>
#include <vector>

#include "estimators/block_bootstrap.h"
#include "knee_scoring.h"

using namespace jointfit;
using namespace jointfit_test;

namespace {
std::vector<double> ar1Series(int n, double phi, std::uint64_t seed) {
  Rng rng(seed);
  std::vector<double> x(static_cast<std::size_t>(n));
  double v = rng.normal();
  for (int i = 0; i < n; ++i) {
    if (i > 0) v = phi * v + std::sqrt(1 - phi * phi) * rng.normal();
    x[i] = v;
  }
  return x;
}
}  // namespace

TEST(BlockBootstrap, LongRunRatioOfAnAr1MatchesItsTheory) {
  // (1 + phi) / (1 - phi): 1, 3, 9 for phi = 0, 0.5, 0.8; averaged over 20 series of 4000.
  for (double phi : {0.0, 0.5, 0.8}) {
    double ratio = 0;
    for (int s = 0; s < 20; ++s) ratio += serialDependence(ar1Series(4000, phi, 100 + s)).longRunRatio() / 20;
    const double expected = (1 + phi) / (1 - phi);
    EXPECT_NEAR(ratio, expected, 0.15 * expected) << "phi " << phi;
    EXPECT_NEAR(ar1FromLongRunRatio(ratio), phi, 0.06) << "phi " << phi;
  }
}

TEST(BlockBootstrap, WhiteNoiseGetsBlocksOfOneOrTwoFrames) {
  // The rule's n^(1/3) factor gives white noise a few frames by chance; an AR(1) of 0.9 gets tens.
  double mean = 0;
  for (int s = 0; s < 10; ++s) {
    const double b = serialDependence(ar1Series(1000, 0.0, s)).circularBlock;
    EXPECT_LE(b, 5.0);
    mean += b / 10;
  }
  EXPECT_LE(mean, 3.0);
  EXPECT_GE(serialDependence(ar1Series(1000, 0.9, 1)).circularBlock, 15.0);
  EXPECT_EQ(serialDependence(std::vector<double>(100, 3.0)).circularBlock, 1.0);  // no variance
}

TEST(BlockBootstrap, CircularBlocksAreContiguousAndWrap) {
  Rng rng(5);
  std::vector<int> sel;
  circularBlockResample(10, 4, rng, sel);
  ASSERT_EQ(sel.size(), 10u);
  for (int i = 1; i < 10; ++i)
    if (i % 4 != 0) EXPECT_EQ(sel[i], (sel[i - 1] + 1) % 10) << i;
}

// On a simulated knee with collective AR(1) artefact of known correlation: the chosen block
// length grows with the correlation, and the block bootstrap's 95% cone and spread cover the
// true error in roughly 95% of trials, where the frame-wise bootstrap under-covers.
TEST(BlockBootstrap, BlockLengthGrowsWithCorrelationAndBlocksCoverTheTrueError) {
  const int trials = 30;
  double previousBlock = 0;
  for (double phi : {0.0, 0.7, 0.9}) {
    int coverBlock[2] = {0, 0}, coverFrames[2] = {0, 0}, n = 0;
    double blockSum = 0;
    for (int k = 0; k < trials; ++k) {
      KneeOptions ko;
      ko.frames = 1000;
      ko.romDeg = 40;
      ko.artefactMm = 1.5;
      ko.noiseMm = 0.5;
      ko.artefact = Artefact::Ar1;
      ko.ar1Phi = phi;
      ko.motionSeed = 11;
      ko.artefactSeed = 1000 + k;
      const Knee knee = makeKnee(ko);
      EstimateOptions block, frames;
      block.bootstrap = frames.bootstrap = 100;
      frames.bootstrapMode = BootstrapMode::Frames;
      const KneeScore b = scoreKnee(knee, Method::Sara, block), f = scoreKnee(knee, Method::Sara, frames);
      ASSERT_TRUE(b.ok && f.ok);
      ASSERT_EQ(b.result.bootstrap.mode, BootstrapMode::Block);
      ASSERT_EQ(f.result.bootstrap.blockLength, 1);
      ++n;
      blockSum += b.result.bootstrap.blockLength;
      coverBlock[0] += b.angleDeg <= b.result.bootstrap.coneHalfAngleDeg;
      coverBlock[1] += b.pointMm <= b.result.bootstrap.pointSpreadMm;
      coverFrames[0] += f.angleDeg <= f.result.bootstrap.coneHalfAngleDeg;
      coverFrames[1] += f.pointMm <= f.result.bootstrap.pointSpreadMm;
    }
    const double meanBlock = blockSum / n;
    std::printf("phi %.2f: mean block length %.1f frames; coverage cone/spread block %.2f/%.2f, frames %.2f/%.2f\n", phi,
                meanBlock, double(coverBlock[0]) / n, double(coverBlock[1]) / n, double(coverFrames[0]) / n,
                double(coverFrames[1]) / n);
    EXPECT_GT(meanBlock, previousBlock) << "phi " << phi;
    previousBlock = meanBlock;
    if (phi == 0.0) EXPECT_LE(meanBlock, 3.0);
    if (phi >= 0.7) {
      for (int c = 0; c < 2; ++c) {
        EXPECT_GE(coverBlock[c], 0.8 * n) << "phi " << phi << (c ? " spread" : " cone");
        EXPECT_LE(coverFrames[c], coverBlock[c] - 0.25 * n) << "phi " << phi << (c ? " spread" : " cone");
      }
    }
  }
}
