// analysis/plausibility.h on the real functional hips: the hip computed from the shank across a
// bending knee (what the segment suggestion used to propose on Test_func_lhip) is flagged by the
// residual test (its centre stays within 30 mm of the Harrington prediction, so that test is
// silent); the pelvis -> thigh-cluster hip is not flagged at all. A hip centre moved far from the
// pelvis is. And the explained residual on known geometry.
#include "analysis/plausibility.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <string>
#include <vector>

#include "test_data.h"

using namespace jointfit;

namespace {

std::vector<int> indices(const Trial& t, const std::vector<std::string>& labels) {
  std::vector<int> out;
  for (const auto& l : labels) out.push_back(t.find(l));
  return out;
}

Analysis scoreOf(const Trial& t, const std::vector<std::string>& ref, const std::vector<std::string>& mov) {
  AnalysisRequest q;
  q.reference = indices(t, ref);
  q.moving = indices(t, mov);
  q.methods = {Method::Score};
  q.anatomy.fileName = "Test_func_lhip.c3d";
  return analyse(t, q);
}

}  // namespace

TEST(Plausibility, ExplainedResidualOnKnownGeometry) {
  // Four markers at radius 50 mm about the origin: rho = 50. A point 150 mm away: 1 + 9 = 10.
  Eigen::Matrix3Xd shape(3, 4);
  shape << 50, -50, 0, 0, 0, 0, 50, -50, 0, 0, 0, 0;
  EXPECT_NEAR(explainedResidualTerm(shape, 2.0, Eigen::Vector3d(0, 0, 150)), 4.0 * 10.0, 1e-9);
  EXPECT_NEAR(explainedResidualTerm(shape, 2.0, Eigen::Vector3d::Zero()), 4.0, 1e-9);
}

TEST(Plausibility, HipFromTheShankIsFlaggedAndFromTheThighIsNot) {
  const Trial t = jointfit_test::readDataTrial("c3d/Test_func_lhip.c3d");
  ASSERT_GT(t.markers, 0);
  const std::vector<std::string> pelvis{"LASI", "RASI", "LPSI", "RPSI", "S3"};
  const Analysis good = scoreOf(t, pelvis, {"LTHI", "LTHIB", "LTHID"});
  ASSERT_EQ(good.status, Status::Ok) << good.message;
  ASSERT_TRUE(good.outputs[0].result.ok());
  EXPECT_TRUE(good.outputs[0].result.plausibility.empty())
      << good.outputs[0].result.plausibility.front();
  const Analysis bad = scoreOf(t, pelvis, {"LKNE", "LKNEM", "LTIB", "LTIBF", "LTIBD", "LANK", "LANKM"});
  ASSERT_EQ(bad.status, Status::Ok) << bad.message;
  const Result& r = bad.outputs[0].result;
  ASSERT_TRUE(r.ok());
  std::string all;
  for (const auto& p : r.plausibility) all += p + "\n";
  std::printf("shank hip: residual %.1f mm; %s", r.residualRmsMm, all.c_str());
  EXPECT_NE(all.find("not be one bone"), std::string::npos) << all;
  // Each finding is a warning too.
  for (const auto& p : r.plausibility)
    EXPECT_NE(std::find(r.warnings.begin(), r.warnings.end(), p), r.warnings.end());
}

TEST(Plausibility, PelvisMarkersThatDeformTogetherAreNotCalledNonRigid) {
  // Test_func_rhip: S3 and LPSI follow the hip angle by 5-6 mm against a three-marker core, as the
  // whole pelvis's skin does; their distances to the core vary less than the core's own.
  const Trial t = jointfit_test::readDataTrial("c3d/Test_func_rhip.c3d");
  ASSERT_GT(t.markers, 0);
  AnalysisRequest q;
  q.reference = indices(t, {"S3", "LASI", "RASI", "LPSI", "RPSI"});
  q.moving = indices(t, {"RTHI", "RTHIB", "RTHID"});
  q.methods = {Method::Score};
  const Analysis a = analyse(t, q);
  ASSERT_EQ(a.status, Status::Ok) << a.message;
  EXPECT_TRUE(a.referenceRigidity.nonRigid.empty());
  EXPECT_TRUE(a.nonRigidMarkers.empty());
  // Knee epicondyles on the thigh slide against it: still named (Test_func_rknee).
  const Trial k = jointfit_test::readDataTrial("c3d/Test_func_rknee.c3d");
  AnalysisRequest kq;
  kq.reference = indices(k, {"RTHI", "RTHIB", "RTHID", "RKNE", "RKNEM"});
  kq.moving = indices(k, {"RTIB", "RTIBF", "RTIBD"});
  kq.methods = {Method::Sara};
  const Analysis b = analyse(k, kq);
  ASSERT_EQ(b.status, Status::Ok) << b.message;
  EXPECT_EQ(b.referenceRigidity.nonRigid.size(), 2u);
}
