// One hinge-or-ball rule for every method, calibrated to the trial's own noise and angles.
//
// The SARA system (Ehrig et al. 2007, Eq. 2) has the singular values sigma_k of the stacked
// [R_i -S_i]; with Q_i = R_i^T S_i they are sqrt(n -+ s_j), s_j the singular values of sum_i Q_i,
// so sigma6^2 = n - s_1 and sigma5^2 = n - s_2 depend on the relative rotations only. A perfect
// hinge has sigma6 = 0; the noise of the two poses makes sigma6/sigma5 of a perfect hinge grow as
// the rotation shrinks (about sqrt(2) tau / SD(theta) for orientation noise tau per axis), so a
// fixed cut-off calls a small noisy hinge a ball joint. The reading compares the observed ratio
// with the ratio that a perfect hinge turning through this trial's own angles, with this trial's
// own pose noise, gives (a seeded simulation; see readJoint).
#pragma once
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <vector>

#include "estimators/estimators.h"
#include "pose/pose.h"

namespace jointfit {

/// Covariance (rad^2, local frame) of the rotation vector of a segment's pose, from its rigid-fit
/// residuals and its shape: the marker noise variance s^2 = median over frames of
/// sum(residual^2) / (3 m - 6) (m visible markers; the median of chi^2 corrected to its mean), and
/// Cov = s^2 (sum_k |r_k|^2 I - r_k r_k^T)^-1 for the shape's markers r_k about their centroid, the
/// first-order covariance of a least-squares rigid fit (Söderkvist & Wedin 1993). Zero when the
/// residuals are all zero (exact data) or the segment has no pose.
Eigen::Matrix3d orientationNoise(const SegmentPoses& poses);

/// The reading on the selected frames. Observed: r = sigma6/sigma5 of the SARA system. Expected:
/// K seeded virtual trials of a perfect hinge about the observed axis (the principal singular
/// direction of sum Q_i) turning by this trial's own angles about it (the twist of Q_i relative to
/// their mean rotation), with both poses perturbed by their measured orientation noise
/// (JointData::orientationCov*); their median ratio r_h and 95th percentile r_95. On a trial of
/// more than maxDrawFrames frames the virtual hinges turn through that many of its frames, spread
/// evenly, and each draw's sum is scaled to the trial's n frames (mean x n/m, spread x sqrt(n/m)):
/// the cost no longer grows with the trial, and the reading agrees with the all-frame one
/// (joint_reading_test.cpp).
///   hinge:   r <= max(kConsistentFactor r_95, kHingeAllowance)   (consistent with a noisy hinge,
///            allowing the off-axis motion of anatomical hinges)
///   ball:    r >= max(kBallFactor r_95, kBallFloor)                (well above it)
///   unclear: in between.
/// Invalid (valid = false) when there are fewer than 3 frames or no rotation.
JointReading readJoint(const JointData& data, const std::vector<int>& sel, int maxDrawFrames = 400);
/// The same with each frame's relative rotation Q_i as a unit quaternion (relative[i], i indexing
/// the joint data, as motionRange gives them): the per-frame work is then a few products.
/// hingeAllowance: the ratio up to which off-axis motion is still read as an anatomical hinge
/// (kHingeAllowance); analyse() passes 0 when the labels or the user name the joint a hip, so that
/// a hip moved mostly in flexion (gait: sigma6/sigma5 about 0.27) is not called a hinge.
JointReading readJoint(const JointData& data, const std::vector<int>& sel, const std::vector<Eigen::Quaterniond>& relative,
                       int maxDrawFrames = 400, double hingeAllowance = -1);
/// Anatomical hinges are not perfect: a knee's secondary rotations that are not coupled to
/// flexion raise sigma6/sigma5 above the noise alone; up to this ratio the motion is still read
/// as a hinge (the default of readJoint's hingeAllowance; a named hip gets none). The data: the
/// functional knee trials Test_func_lknee/rknee (RoM 137-140 deg) read 0.08-0.09; a knee's
/// uncoupled ab/adduction and rotation of 3-4 deg SD over a 40 deg flexion (SD about 14 deg) give
/// 0.2-0.3, so 0.3 keeps small-range knees hinges. A hip moved mostly in flexion reads below it
/// too (the Eb015 gait trials, pelvis -> thigh: 0.27; the functional hips 0.62-0.74), which is
/// why a joint named a hip gets no allowance.
constexpr double kHingeAllowance = 0.3;

}  // namespace jointfit
