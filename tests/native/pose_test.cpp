#include "pose/pose.h"

#include "estimators/joint_data.h"

#include <Eigen/Geometry>
#include <cmath>

#include "eigen_near.h"
#include "synthetic.h"

using namespace jointfit;
using jointfit_test::makeSynthetic;
using jointfit_test::SyntheticOptions;

TEST(Pose, ReproducesEveryNoiseFreeMarkerExactly) {
  const auto s = makeSynthetic(SyntheticOptions{});
  const SegmentPoses p = estimatePoses(s.trial, s.reference);
  ASSERT_EQ(p.status, Status::Ok) << p.message;
  EXPECT_EQ(p.framesWithPose, s.trial.frames);
  for (int f = 0; f < s.trial.frames; ++f) {
    EXPECT_LT(p.maxResidualMm[f], 1e-9);
    for (int k = 0; k < 4; ++k)
      EXPECT_EIGEN_NEAR(Eigen::Vector3d(p.R[f] * p.shapeLocal.col(k) + p.t[f]), s.trial.at(f, s.reference[k]), 1e-9);
  }
}

TEST(Pose, LocalFrameHasCentroidOriginAndLabAxesAtTheFirstFullFrame) {
  const auto s = makeSynthetic(SyntheticOptions{});
  const SegmentPoses p = estimatePoses(s.trial, s.moving);
  ASSERT_EQ(p.status, Status::Ok);
  EXPECT_EIGEN_NEAR(Eigen::Vector3d(p.shapeLocal.rowwise().mean()), Eigen::Vector3d::Zero(), 1e-10);
  EXPECT_EIGEN_NEAR(p.R[0], Eigen::Matrix3d::Identity(), 1e-10);
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
  for (int k = 0; k < 4; ++k) centroid += s.trial.at(0, s.moving[k]) / 4.0;
  EXPECT_EIGEN_NEAR(p.t[0], centroid, 1e-10);
}

TEST(Pose, FastPathAgreesWithUmeyamaOnNoisyDataWithGaps) {
  SyntheticOptions o;
  o.noiseSdMm = 1.0;
  o.gapFraction = 0.1;
  const auto s = makeSynthetic(o);
  PoseOptions slow;
  slow.fastRotation = false;
  const SegmentPoses a = estimatePoses(s.trial, s.reference);
  const SegmentPoses b = estimatePoses(s.trial, s.reference, slow);
  ASSERT_EQ(a.status, Status::Ok);
  ASSERT_EQ(b.status, Status::Ok);
  EXPECT_EIGEN_NEAR(a.shapeLocal, b.shapeLocal, 1e-8);
  for (int f = 0; f < s.trial.frames; ++f) {
    ASSERT_EQ(a.issue[f], b.issue[f]);
    if (!a.hasPose(f)) continue;
    EXPECT_EIGEN_NEAR(a.R[f], b.R[f], 1e-9);
    EXPECT_EIGEN_NEAR(a.t[f], b.t[f], 1e-7);
  }
}

// Each pose's quaternion is its rotation (QCP's own, two frames at a time and one at a time, or
// converted where umeyama fitted or markers are missing), and the joint data's relative
// quaternion from them is the rotation R^T S that Q(i) gives.
TEST(Pose, QuaternionsAreTheRotationsOnEveryPathAndGiveTheRelativeRotation) {
  SyntheticOptions o;
  o.noiseSdMm = 1.0;
  o.gapFraction = 0.1;
  o.frames = 301;  // odd: the full-visibility path's lone last frame
  for (const double gaps : {0.0, 0.1}) {
    o.gapFraction = gaps;
    const auto s = makeSynthetic(o);
    for (const bool fast : {true, false}) {
      PoseOptions po;
      po.fastRotation = fast;
      const SegmentPoses a = estimatePoses(s.trial, s.reference, po), b = estimatePoses(s.trial, s.moving, po);
      ASSERT_EQ(a.status, Status::Ok);
      ASSERT_EQ(b.status, Status::Ok);
      ASSERT_EQ(a.q.size(), a.R.size());
      for (int f = 0; f < s.trial.frames; ++f) {
        EXPECT_NEAR(a.q[f].norm(), 1.0, 1e-15);
        // QCP forms R from its quaternion by Eigen's own formula: the same bits where it fitted.
        if (fast && gaps == 0.0) EXPECT_TRUE(a.q[f].toRotationMatrix() == a.R[f]) << "frame " << f;
        EXPECT_EIGEN_NEAR(a.q[f].toRotationMatrix(), a.R[f], 4e-15) << "frame " << f << " gaps " << gaps << " fast " << fast;
      }
      const JointData d = makeJointData(s.trial, a, b, false);
      ASSERT_GT(d.size(), 100);
      ASSERT_EQ(d.qR.size(), d.R.size());
      JointData matrices = d;  // the same rotations without their quaternions: Q(i)'s path
      matrices.qR = {};
      matrices.qS = {};
      for (int i = 0; i < d.size(); ++i) {
        const Eigen::Quaterniond u = d.relativeQuaternion(i), v = matrices.relativeQuaternion(i);
        EXPECT_NEAR(std::abs(u.dot(v)), 1.0, 1e-15);
        EXPECT_EIGEN_NEAR(u.toRotationMatrix(), d.Q(i), 1e-14);
      }
    }
  }
}

TEST(Pose, FramesWithFewerThanThreeVisibleMarkersAreLeftOutAndCounted) {
  auto s = makeSynthetic(SyntheticOptions{});
  const double nan = std::nan("");
  for (int f : {3, 4, 50})
    for (int k : {0, 1})
      for (int c = 0; c < 3; ++c) s.trial.xyz[(f * 8 + k) * 3 + c] = nan;
  for (int c = 0; c < 3; ++c) s.trial.xyz[(7 * 8 + 2) * 3 + c] = nan;  // one missing: still a pose
  const SegmentPoses p = estimatePoses(s.trial, s.reference);
  ASSERT_EQ(p.status, Status::Ok);
  EXPECT_EQ(p.framesTooFewMarkers, 3);
  EXPECT_EQ(p.issue[4], FrameIssue::TooFewMarkers);
  EXPECT_TRUE(p.hasPose(7));
  EXPECT_EQ(p.visibleCount[7], 3);
  EXPECT_LT(p.maxResidualMm[7], 1e-9);
  EXPECT_EQ(p.framesWithPose, s.trial.frames - 3);
}

TEST(Pose, LabelSwapIsFlaggedNonRigidAndLeftOutUnlessKept) {
  auto s = makeSynthetic(SyntheticOptions{});
  // Swap markers R1 and R3 from frame 150 on (a label swap in a real file).
  for (int f = 150; f < s.trial.frames; ++f)
    for (int c = 0; c < 3; ++c) std::swap(s.trial.xyz[(f * 8 + 0) * 3 + c], s.trial.xyz[(f * 8 + 2) * 3 + c]);
  const SegmentPoses p = estimatePoses(s.trial, s.reference);
  ASSERT_EQ(p.status, Status::Ok);
  EXPECT_EQ(p.framesNonRigid, 50);
  EXPECT_EQ(p.framesWithPose, 150);
  for (int f = 0; f < s.trial.frames; ++f) EXPECT_EQ(p.hasPose(f), f < 150) << f;
  EXPECT_EQ(p.issue[160], FrameIssue::NonRigid);
  // The shape is the unswapped one: early frames still fit exactly.
  EXPECT_LT(p.maxResidualMm[10], 1e-9);
  PoseOptions keep;
  keep.keepNonRigid = true;
  const SegmentPoses k = estimatePoses(s.trial, s.reference, keep);
  EXPECT_EQ(k.framesWithPose, 200);
  EXPECT_EQ(k.framesNonRigid, 50);
  EXPECT_EQ(k.nonRigid[160], 1);
  EXPECT_TRUE(k.hasPose(160));
}

TEST(Pose, SkinNoiseIsNotMistakenForNonRigidity) {
  SyntheticOptions o;
  o.noiseSdMm = 2.0;
  o.frames = 2000;
  const auto s = makeSynthetic(o);
  const SegmentPoses p = estimatePoses(s.trial, s.moving);
  ASSERT_EQ(p.status, Status::Ok);
  EXPECT_EQ(p.framesNonRigid, 0);
}

TEST(Pose, DegenerateSegmentsGiveSpecificStatuses) {
  auto s = makeSynthetic(SyntheticOptions{});
  EXPECT_EQ(estimatePoses(s.trial, {0, 1}).status, Status::TooFewMarkers);
  EXPECT_EQ(estimatePoses(s.trial, {0, 1, 1}).status, Status::InvalidInput);
  EXPECT_EQ(estimatePoses(s.trial, {0, 1, 99}).status, Status::InvalidInput);
  EXPECT_EQ(estimatePoses(s.trial, s.reference, 10, 5).status, Status::InvalidInput);
  // Collinear markers.
  Trial line = s.trial;
  for (int f = 0; f < line.frames; ++f)
    for (int k = 0; k < 4; ++k) {
      double* x = &line.xyz[(f * 8 + k) * 3];
      x[0] = 10.0 * k + f; x[1] = 2.0 * k; x[2] = 0.0;
    }
  const SegmentPoses c = estimatePoses(line, s.reference);
  EXPECT_EQ(c.status, Status::Collinear);
  EXPECT_FALSE(c.message.empty());
  // All NaN.
  Trial empty = s.trial;
  for (double& v : empty.xyz) v = std::nan("");
  const SegmentPoses e = estimatePoses(empty, s.reference);
  EXPECT_EQ(e.status, Status::TooFewFrames);
  // One frame is enough for a pose.
  Trial one = s.trial;
  one.frames = 1;
  one.xyz.resize(24);
  EXPECT_EQ(estimatePoses(one, s.reference).status, Status::Ok);
}

TEST(Pose, FrameRangeExcludesTheRest) {
  const auto s = makeSynthetic(SyntheticOptions{});
  const SegmentPoses p = estimatePoses(s.trial, s.reference, 20, 59);
  ASSERT_EQ(p.status, Status::Ok);
  EXPECT_EQ(p.framesWithPose, 40);
  EXPECT_EQ(p.framesExcluded, 160);
  EXPECT_EQ(p.issue[19], FrameIssue::Excluded);
  EXPECT_TRUE(p.hasPose(20));
  EXPECT_EQ(p.issue[60], FrameIssue::Excluded);
}

// The full-visibility fast path (one pass: each frame's markers tested as they are read) gives
// way to the general path at the first frame with a marker missing. A marker missing only in the
// last frame ends the fast pass there: the general path's shape is built from the other frames,
// the same frames as for the range without the last one (the fast path), so every other pose is
// the same to the bit, and the last frame has a pose from its three visible markers.
TEST(Pose, AMarkerMissingInTheLastFrameOnlyLeavesTheOtherPosesAsWithoutThatFrame) {
  SyntheticOptions o;
  o.frames = 1000;  // more than the 500 shape frames: they are spread over the range
  o.noiseSdMm = 1.0;
  auto s = makeSynthetic(o);
  const int last = o.frames - 1;
  for (int c = 0; c < 3; ++c) s.trial.xyz[(static_cast<std::size_t>(last) * 8 + s.reference[0]) * 3 + c] = std::nan("");
  const SegmentPoses withGap = estimatePoses(s.trial, s.reference);
  const SegmentPoses without = estimatePoses(s.trial, s.reference, 0, last - 1);
  ASSERT_EQ(withGap.status, Status::Ok) << withGap.message;
  ASSERT_EQ(without.status, Status::Ok) << without.message;
  EXPECT_EQ(withGap.shapeFrames, 500);
  EXPECT_TRUE(withGap.shapeLocal == without.shapeLocal);
  for (int f = 0; f < last; ++f) {
    ASSERT_TRUE(withGap.hasPose(f) && without.hasPose(f)) << f;
    EXPECT_TRUE(withGap.R[f] == without.R[f] && withGap.t[f] == without.t[f]) << f;
    EXPECT_EQ(withGap.rmsResidualMm[f], without.rmsResidualMm[f]) << f;
    EXPECT_EQ(withGap.visibleCount[f], 4);
    EXPECT_EQ(without.visibleCount[f], 4);
  }
  EXPECT_TRUE(withGap.hasPose(last));
  EXPECT_EQ(withGap.visibleCount[last], 3);
  EXPECT_EQ(without.issue[last], FrameIssue::Excluded);
  EXPECT_EQ(without.visibleCount[last], 0);
}
