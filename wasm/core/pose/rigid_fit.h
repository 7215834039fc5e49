// Least-squares rotation between two point sets (the absolute orientation problem).
#pragma once
#include <Eigen/Core>

#include "util/lanes.h"

namespace jointfit {

/// Rotation R (det +1) minimising sum_k |R a_k - b_k|^2 for centred point sets given through
/// their cross-covariance H = sum_k a_k b_k^T (3x3) and E0 = (sum |a_k|^2 + sum |b_k|^2) / 2.
///
/// Theobald (2005, Acta Cryst A 61:478) QCP: the optimal unit quaternion is the eigenvector of
/// Horn's (1987, J Opt Soc Am A 4:629) symmetric 4x4 key matrix K(H) for its largest eigenvalue
/// lambda_max, found by Newton's method on the characteristic polynomial
///   P(l) = l^4 + c2 l^2 + c1 l + c0,  c2 = -2 |H|_F^2, c1 = -8 det H, c0 = det K,
/// started at E0 >= lambda_max; the eigenvector is a column of adj(K - lambda_max I).
/// Returns false when that eigenvector is ill-determined (lambda_max nearly repeated: collinear
/// or coincident points), so the caller can fall back to an SVD.
bool qcpRotation(const Eigen::Matrix3d& H, double E0, Eigen::Matrix3d& R);
/// The same on arrays: H and R row-major (R is not a rotation where false is returned). With
/// `unit`, also R's unit quaternion (w, x, y, z), the one R is formed from.
bool qcpRotation(const double H[9], double E0, double R[9], double* unit = nullptr);
/// The same for two independent problems at once, one per lane of util/lanes.h (the same
/// operations per problem, so the same bits as the one-problem call); ok[i]: lane i's result.
void qcpRotation(const lanes::F64x2 H[9], lanes::F64x2 E0, lanes::F64x2 R[9], bool ok[2], lanes::F64x2* unit = nullptr);

/// qcpRotation of two independent problems at once (a and b), their Newton iterations and
/// adjugate minors in the two lanes of util/lanes.h: the same operations per problem as
/// qcpRotation, so the same bits; ok[i] is what qcpRotation would return (R untouched if false).
void qcpRotation2(const Eigen::Matrix3d& Ha, double Ea, const Eigen::Matrix3d& Hb, double Eb, Eigen::Matrix3d& Ra,
                  Eigen::Matrix3d& Rb, bool ok[2]);

/// Reference implementation: Eigen::umeyama without scaling, for points in columns.
void umeyamaRotation(const Eigen::Matrix3Xd& local, const Eigen::Matrix3Xd& lab, Eigen::Matrix3d& R,
                     Eigen::Vector3d& t);

}  // namespace jointfit
