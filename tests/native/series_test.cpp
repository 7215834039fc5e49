// Series (util/series.h): views share storage, writes copy first (a series behaves as a value),
// and the joint data views the poses when the frames with both poses are contiguous.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "analysis/analysis.h"
#include "estimators/joint_data.h"
#include "simulation/virtual_joint.h"
#include "util/series.h"

namespace jointfit {
namespace {

TEST(Series, ViewsShareAndWritesCopyFirst) {
  Series<int> a;
  for (int i = 0; i < 10; ++i) a.push_back(i);
  const Series<int> v = a.view(3, 4);
  ASSERT_EQ(v.size(), 4u);
  EXPECT_EQ(v[0], 3);
  EXPECT_EQ(v.back(), 6);
  EXPECT_EQ(&v[0], &a[3]);  // no copy
  EXPECT_TRUE(v.sharesWith(a));
  // A write to the source does not change the view: the source copies first, as it is shared.
  a.writable()[3] = 100;
  EXPECT_EQ(v[0], 3);
  EXPECT_EQ(a[3], 100);
  EXPECT_FALSE(v.sharesWith(a));
  // A write to a view makes it a series of its own, of exactly the values it viewed.
  Series<int> w = a.view(0, 2);
  w.writable()[1] = -1;
  EXPECT_EQ(w.size(), 2u);
  EXPECT_EQ(w[1], -1);
  EXPECT_EQ(a[1], 1);
  w.push_back(7);
  EXPECT_EQ(w.size(), 3u);
  EXPECT_EQ(a.size(), 10u);
  // Copies are values; a moved-from series is empty; the storage outlives the source.
  Series<int> c = a;
  c.writable()[0] = 42;
  EXPECT_EQ(a[0], 0);
  Series<int> m = std::move(c);
  EXPECT_EQ(m[0], 42);
  EXPECT_TRUE(c.empty());  // NOLINT(bugprone-use-after-move): the moved-from state is specified
  Series<int> kept;
  {
    Series<int> src(5, 9);
    kept = src.view(1, 3);
  }
  EXPECT_EQ(kept.size(), 3u);
  EXPECT_EQ(kept[2], 9);
  // An unshared, whole series writes in place.
  Series<int> own(4, 1);
  const int* before = own.begin();
  own.writable()[2] = 5;
  EXPECT_EQ(own.begin(), before);
}

SimulatedTrial hinge(int frames) {
  SimulationOptions o;
  o.scenario = Scenario::B;
  o.frames = frames;
  o.seed = 3;
  return simulateHinge(o);
}

TEST(Series, JointDataViewsThePosesOfAContiguousRangeAndCopiesAcrossGaps) {
  SimulatedTrial sim = hinge(600);
  // Every frame with both poses: a view of the whole; a frame range: a view of that range.
  for (int first : {0, 100}) {
    const int last = first == 0 ? sim.trial.frames - 1 : 449;
    const SegmentPoses a = estimatePoses(sim.trial, sim.reference, first, last);
    const SegmentPoses b = estimatePoses(sim.trial, sim.moving, first, last);
    const JointData d = makeJointData(sim.trial, a, b);
    ASSERT_EQ(d.size(), last - first + 1);
    EXPECT_TRUE(d.R.sharesWith(a.R) && d.t.sharesWith(a.t) && d.S.sharesWith(b.R) && d.d.sharesWith(b.t));
    EXPECT_EQ(&d.R[0], &a.R[first]);
    EXPECT_EQ(&d.d[d.size() - 1], &b.t[last]);
  }
  // A gap in one segment: the frames with both poses are not contiguous, so they are gathered.
  const double nan = std::numeric_limits<double>::quiet_NaN();
  for (int f = 200; f < 210; ++f)
    for (int m : sim.reference)
      for (int k = 0; k < 3; ++k) sim.trial.xyz[(static_cast<std::size_t>(f) * sim.trial.markers + m) * 3 + k] = nan;
  const SegmentPoses a = estimatePoses(sim.trial, sim.reference), b = estimatePoses(sim.trial, sim.moving);
  const JointData d = makeJointData(sim.trial, a, b);
  ASSERT_EQ(d.size(), sim.trial.frames - 10);
  EXPECT_FALSE(d.R.sharesWith(a.R));
  for (int i = 0; i < d.size(); ++i) {
    const int f = d.frames[i];
    ASSERT_EQ(d.R[i], a.R[f]);
    ASSERT_EQ(d.S[i], b.R[f]);
    ASSERT_EQ(d.t[i], a.t[f]);
    ASSERT_EQ(d.d[i], b.t[f]);
  }
  EXPECT_EQ(d.frames[199], 199);
  EXPECT_EQ(d.frames[200], 210);
}

TEST(Series, AnAnalysisCopiedOrMovedKeepsItsJointData) {
  const SimulatedTrial sim = hinge(800);
  AnalysisRequest q;
  q.reference = sim.reference;
  q.moving = sim.moving;
  q.methods = {Method::Sara};
  Analysis a = analyse(sim.trial, q);
  ASSERT_EQ(a.status, Status::Ok) << a.message;
  ASSERT_TRUE(a.data.R.sharesWith(a.reference.R));
  const Eigen::Matrix3d Q5 = a.data.Q(5);
  const Analysis copy = a;
  Analysis moved = std::move(a);
  a = Analysis{};  // the source's poses gone: the copies keep their storage
  EXPECT_EQ(copy.data.Q(5), Q5);
  EXPECT_EQ(moved.data.Q(5), Q5);
  EXPECT_EQ(copy.outputs[0].result.axisRef.direction, moved.outputs[0].result.axisRef.direction);
}

}  // namespace
}  // namespace jointfit
