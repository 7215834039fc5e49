// util/so3.h: the exponential maps against Eigen's angle-axis rotation, the logarithms as their
// inverses (and the lane form the same bits in lanes and one at a time), and the twist about an
// axis in its two forms.
#include "util/so3.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>

using namespace jointfit;

// The virtual hinges' noise rotations (expRotation): Rodrigues' formula with A = sin a / a and
// B = (1 - cos a) / a^2 as series below 0.05 rad, against Eigen's AngleAxis on both sides of that
// bound, on tiny and on large rotations.
TEST(So3, NoiseRotationsAreTheRotationsOfTheirVectors) {
  const Eigen::Vector3d axis = Eigen::Vector3d(0.3, -0.5, 0.8).normalized();
  for (double a : {0.0, 1e-9, 1e-4, 0.003, 0.02, 0.0499, 0.05, 0.0501, 0.2, 1.0, 3.0}) {
    const Eigen::Matrix3d R = expRotation(a * axis);
    const Eigen::Matrix3d E = Eigen::AngleAxisd(a, axis).toRotationMatrix();
    EXPECT_LT((R - E).cwiseAbs().maxCoeff(), 4e-16) << a;
    EXPECT_LT((R.transpose() * R - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff(), 1e-15) << a;
  }
}

TEST(So3, AngleAxisExponentialIsTheIdentityOnlyAtOrBelowItsCutOff) {
  const Eigen::Vector3d v(1e-16, 0, 0);
  EXPECT_EQ(expRotationAngleAxis(v, 1e-15), Eigen::Matrix3d::Identity());
  EXPECT_EQ(expRotationAngleAxis(v, 0.0), Eigen::AngleAxisd(1e-16, Eigen::Vector3d::UnitX()).toRotationMatrix());
  EXPECT_EQ(expRotationAngleAxis(Eigen::Vector3d::Zero(), 0.0), Eigen::Matrix3d::Identity());
}

TEST(So3, LogarithmsInvertTheExponential) {
  const Eigen::Vector3d axis = Eigen::Vector3d(-0.2, 0.9, 0.4).normalized();
  for (double a : {1e-6, 0.01, 0.5, 2.0, 3.1}) {
    const Eigen::Vector3d v = a * axis;
    const Eigen::Quaterniond q(expRotation(v));
    EXPECT_LT((logRotation(q) - v).norm(), 1e-13) << a;
    const Eigen::Quaterniond flipped(-q.w(), -q.x(), -q.y(), -q.z());  // the same rotation
    EXPECT_LT((logRotation(flipped) - v).norm(), 1e-13) << a;
    double rx, ry, rz;
    logRotationLanes(flipped.w(), flipped.x(), flipped.y(), flipped.z(), rx, ry, rz);
    EXPECT_LT((Eigen::Vector3d(rx, ry, rz) - v).norm(), 1e-13) << a;
  }
  EXPECT_EQ(logRotation(Eigen::Quaterniond::Identity()), Eigen::Vector3d::Zero());
}

TEST(So3, LaneLogarithmHasTheBitsOfTheScalarOne) {
  const Eigen::Quaterniond q0 = Eigen::Quaterniond(0.3, -0.4, 0.5, 0.7).normalized();
  const Eigen::Quaterniond q1 = Eigen::Quaterniond(-0.9, 0.1, 0.2, -0.3).normalized();
  using lanes::F64x2;
  F64x2 rx, ry, rz;
  logRotationLanes(F64x2::of(q0.w(), q1.w()), F64x2::of(q0.x(), q1.x()), F64x2::of(q0.y(), q1.y()),
                   F64x2::of(q0.z(), q1.z()), rx, ry, rz);
  double sx, sy, sz;
  logRotationLanes(q0.w(), q0.x(), q0.y(), q0.z(), sx, sy, sz);
  EXPECT_EQ(rx.lane0(), sx); EXPECT_EQ(ry.lane0(), sy); EXPECT_EQ(rz.lane0(), sz);
  logRotationLanes(q1.w(), q1.x(), q1.y(), q1.z(), sx, sy, sz);
  EXPECT_EQ(rx.lane1(), sx); EXPECT_EQ(ry.lane1(), sy); EXPECT_EQ(rz.lane1(), sz);
}

// q = swing * twist: the twist turns about a by the angle it was built with, the swing's axis is
// perpendicular to a, and the product form (TwistOfProduct, q r for a fixed r) gives the angle of
// the twist of the product.
TEST(So3, TwistAboutAnAxis) {
  const Eigen::Vector3d a = Eigen::Vector3d(0.1, 0.2, 0.97).normalized();
  const Eigen::Vector3d off = a.unitOrthogonal();
  for (double theta : {-2.5, -0.3, 0.0, 0.7, 3.0}) {
    const Eigen::Quaterniond q = Eigen::Quaterniond(Eigen::AngleAxisd(0.4, off)) * Eigen::Quaterniond(Eigen::AngleAxisd(theta, a));
    const Eigen::Quaterniond twist = twistAbout(q, a);
    EXPECT_NEAR(twistAngle(twist, a), theta, 1e-12) << theta;
    EXPECT_NEAR(logRotation(q * twist.conjugate()).dot(a), 0.0, 1e-12) << theta;
    const Eigen::Quaterniond r = Eigen::Quaterniond(Eigen::AngleAxisd(0.8, Eigen::Vector3d(1, 2, 3).normalized()));
    const TwistOfProduct of(r, a);
    EXPECT_NEAR(std::remainder(of.angle(q) - twistAngle(twistAbout(q * r, a), a), 2 * M_PI), 0.0, 1e-12) << theta;
  }
}
