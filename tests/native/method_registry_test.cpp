// The method registry (estimators/method_registry.h): one line per method, and every lookup that
// reads it agrees with it.
#include <gtest/gtest.h>

#include <set>
#include <string>

#include "estimators/method_registry.h"
#include "joint_test_support.h"

namespace jointfit {
namespace {

TEST(MethodRegistry, HoldsEveryMethodOnceInEnumOrderWithDistinctIdsAndColours) {
  const auto& reg = methodRegistry();
  ASSERT_EQ(static_cast<int>(reg.size()), kMethodCount);
  std::set<std::string> ids, colours;
  for (int k = 0; k < kMethodCount; ++k) {
    EXPECT_EQ(static_cast<int>(reg[k].method), k);
    ids.insert(reg[k].id);
    colours.insert(reg[k].colour);
    EXPECT_EQ(std::string(reg[k].colour).size(), 7u) << reg[k].id;
    Method back;
    ASSERT_TRUE(methodFromName(reg[k].id, back));
    EXPECT_EQ(back, reg[k].method);
  }
  EXPECT_EQ(static_cast<int>(ids.size()), kMethodCount);
  EXPECT_EQ(static_cast<int>(colours.size()), kMethodCount);
  Method m;
  EXPECT_FALSE(methodFromName("Sara", m));
}

TEST(MethodRegistry, AxisAndCentreListsAndNeedsMarkersFollowTheTable) {
  // Every method is in one of the two lists but the fusion (an axis or a centre by the joint).
  EXPECT_EQ(axisMethods().size() + centreMethods().size() + 1, static_cast<std::size_t>(kMethodCount));
  EXPECT_EQ(methodInfo(Method::Fused).family, MethodFamily::Fusion);
  EXPECT_EQ(axisMethods().front(), Method::Sara);
  EXPECT_EQ(axisMethods().back(), Method::AlgebraicAxis);
  EXPECT_EQ(centreMethods().front(), Method::Score);
  for (const MethodInfo& m : methodRegistry()) {
    EXPECT_EQ(isAxisMethod(m.method), m.axis);
    // The fits read the moving markers; the transformation techniques only the poses.
    EXPECT_EQ(needsMarkers(m.method), m.family == MethodFamily::Fit) << m.id;
  }
}

// runMethod dispatches through the table: each line's function answers for its own method.
TEST(MethodRegistry, RunMethodCallsEachLinesFunctionForItsMethod) {
  jointfit_test::SyntheticOptions o;
  o.ball = true;
  o.romDeg = 40;
  const JointData data = jointfit_test::jointData(jointfit_test::makeSynthetic(o));
  for (const MethodInfo& m : methodRegistry()) {
    const Result r = runMethod(m.method, data, allFrames(data), {});
    EXPECT_EQ(r.method, m.method) << m.id;
    EXPECT_EQ(r.isAxis, m.axis) << m.id;
  }
  JointData poseOnly = data;
  poseOnly.movingInRef.clear();
  const Result r = runMethod(Method::SphereGeometric, poseOnly, allFrames(poseOnly), {});
  EXPECT_EQ(r.status, Status::InvalidInput);
}

}  // namespace
}  // namespace jointfit
