// Transformation techniques: SARA, ATT (axes) and SCoRE (centre).
//
// SARA (Ehrig et al. 2007, Eqs. 1-2) minimises
//   f(c1, c2) = sum_i |R_i c1 + t_i - (S_i c2 + d_i)|^2                          Eq. (1)
// over a point c1 in the reference frame and c2 in the moving frame, i.e. the linear
// least-squares problem [R_i  -S_i] (c1; c2) = d_i - t_i stacked over frames     Eq. (2).
// For a hinge the stacked matrix A (3n x 6) has a one-dimensional near-null space spanned by
// v6 = (a_ref; a_mov), the axis direction in both frames; the axis point is the minimum-norm
// solution on the five largest singular values. SCoRE (Ehrig et al. 2006) solves the same
// system at full rank for a centre. ATT first expresses the moving segment in the reference
// frame, Q_i = R_i^T S_i, q_i = R_i^T (d_i - t_i), and solves [I  -Q_i] (c1; c2) = q_i; with
// orthonormal R_i this has the same normal equations as SARA.
//
// Solution paths: SARA and SCoRE by default accumulate the 6x6 normal matrix
//   N = A^T A = [ n I, -sum Q_i ; -sum Q_i^T, n I ],   g = A^T b,
// in one pass (constant memory) and take its eigen-decomposition (sigma_k = sqrt(lambda_k));
// options.stackedSvd forces the SVD of the stacked system (through its QR factor), which ATT
// always uses. Tests check that both paths agree on ill-conditioned cases. The bootstrap forms
// every frame's terms of N and g once (normalEquationTerms) and sums them per resample, through
// the same loop as normalEquations, so that both have the same bits.
#include <Eigen/Eigenvalues>
#include <Eigen/QR>
#include <Eigen/SVD>
#include <cmath>
#include <limits>

#include "estimators/estimators.h"
#include "estimators/geometry.h"

namespace jointfit {
namespace {

using Vector6d = Eigen::Matrix<double, 6, 1>;
using Matrix6d = Eigen::Matrix<double, 6, 6>;

// sigma5 / sigma1 below this: the relative motion has (almost) no rotation, since without
// rotation A has a three-dimensional null space.
constexpr double kNoRotationRatio = 1e-5;
// sigma6 / sigma1 below this: SCoRE's centre is numerically undefined.
constexpr double kSingularRatio = 1e-6;  // above the sqrt(eps) floor of the normal equations

// The decomposition of A (or of N) that every transformation technique needs.
struct Decomposition {
  Eigen::Matrix<double, 6, 1> sigma;  // descending singular values of A
  Matrix6d V;                         // right singular vectors, same order
  Vector6d Utb;                       // sigma_k * (u_k^T b) = v_k^T A^T b
  int n = 0;
};

// Eq. (2)'s decomposition from its normal equations over n frames: sigma_k = sqrt(lambda_k).
Decomposition decomposeNormal(const NormalEquations& ne, int n) {
  const Matrix6d& N = ne.N;
  const Vector6d& g = ne.g;
  Eigen::SelfAdjointEigenSolver<Matrix6d> es(N);
  Decomposition dec;
  dec.n = n;
  for (int k = 0; k < 6; ++k) {
    dec.sigma[k] = std::sqrt(std::max(0.0, es.eigenvalues()[5 - k]));
    dec.V.col(k) = es.eigenvectors().col(5 - k);
  }
  dec.Utb = dec.V.transpose() * g;
  return dec;
}
Decomposition decomposeNormal(const JointData& data, const std::vector<int>& sel) {
  return decomposeNormal(normalEquations(data, sel), static_cast<int>(sel.size()));
}

// The stacked system of SARA (relative = false) or of the ATT (relative = true).
Decomposition decomposeStacked(const JointData& data, const std::vector<int>& sel, bool relative) {
  const Eigen::Index n = static_cast<Eigen::Index>(sel.size());
  Eigen::MatrixXd A(3 * n, 6);
  Eigen::VectorXd b(3 * n);
  for (Eigen::Index r = 0; r < n; ++r) {
    const int i = sel[static_cast<std::size_t>(r)];
    if (relative) {
      A.block<3, 3>(3 * r, 0).setIdentity();
      A.block<3, 3>(3 * r, 3) = -data.Q(i);
      b.segment<3>(3 * r) = data.q(i);
    } else {
      A.block<3, 3>(3 * r, 0) = data.R[i];
      A.block<3, 3>(3 * r, 3) = -data.S[i];
      b.segment<3>(3 * r) = data.d[i] - data.t[i];
    }
  }
  // The SVD of A through its QR factorisation A = Q R (3n x 6 = orthonormal times 6 x 6 upper
  // triangular): R = U_R S V^T gives A = (Q U_R) S V^T, so A has R's singular values and right
  // vectors, computed on a 6 x 6 matrix. U is never formed: sigma_k u_k^T b = v_k^T A^T b.
  Decomposition dec;
  dec.n = static_cast<int>(n);
  const Eigen::HouseholderQR<Eigen::MatrixXd> qr(A);
  const Matrix6d R = qr.matrixQR().topRows<6>().triangularView<Eigen::Upper>();
  const Eigen::JacobiSVD<Matrix6d> svd(R, Eigen::ComputeFullV);
  dec.sigma = svd.singularValues();
  dec.V = svd.matrixV();
  dec.Utb = dec.V.transpose() * (A.transpose() * b);
  return dec;
}

// Minimum-norm least-squares solution on the `rank` largest singular values.
Vector6d solveRank(const Decomposition& dec, int rank) {
  Vector6d x = Vector6d::Zero();
  for (int k = 0; k < rank; ++k) x += dec.V.col(k) * (dec.Utb[k] / (dec.sigma[k] * dec.sigma[k]));
  return x;
}

Result axisFromDecomposition(Method method, const JointData& data, const std::vector<int>& sel,
                             const Decomposition& dec, const EstimateOptions& o) {
  Result r;
  r.method = method;
  r.isAxis = true;
  r.framesUsed = dec.n;
  r.singularValues = dec.sigma;
  const double s1 = dec.sigma[0], s5 = dec.sigma[4], s6 = dec.sigma[5];
  if (!(s5 > kNoRotationRatio * s1))
    return failed(method, Status::NoRotation, "the segments do not rotate relative to each other (sigma5/sigma1 = " +
                                                  std::to_string(s5 / s1) + ")");
  // Whether the motion is a hinge at all is the hinge-or-ball reading's call (joint_reading.h),
  // made once in estimate() for every axis method; here the line is defined whenever sigma5 is.
  (void)s6;
  // Eq. (2): the axis is x + s v6 with x the minimum-norm solution on sigma1..sigma5.
  const Vector6d x = solveRank(dec, 5);
  const Vector6d v6 = dec.V.col(5);
  const Eigen::Vector3d a1 = v6.head<3>(), a2 = v6.tail<3>();
  // Slide along v6 to the point nearest the joint midpoint in both frames.
  const double s = (a1.dot(data.jointRef - x.head<3>()) + a2.dot(data.jointMov - x.tail<3>())) /
                   (a1.squaredNorm() + a2.squaredNorm());
  r.axisRef.point = x.head<3>() + s * a1;
  r.axisMov.point = x.tail<3>() + s * a2;
  r.axisRef.direction = a1.normalized();
  r.axisMov.direction = a2.normalized();
  if (r.axisRef.direction.dot(canonicalDirection(r.axisRef.direction)) < 0) {
    r.axisRef.direction = -r.axisRef.direction;
    r.axisMov.direction = -r.axisMov.direction;
  }
  // Residuals: distance between the axis point as carried by each segment, and the angle
  // between the axis directions as carried by each segment.
  if (o.residuals) {
    double ss = 0.0, angles = 0.0;
    for (int i : sel) {
      ss += (data.R[i] * r.axisRef.point + data.t[i] - data.S[i] * r.axisMov.point - data.d[i]).squaredNorm();
      const double c = (data.R[i] * r.axisRef.direction).dot(data.S[i] * r.axisMov.direction);
      angles += deg(std::acos(std::max(-1.0, std::min(1.0, c))));
    }
    r.residualRmsMm = std::sqrt(ss / dec.n);
    r.axisMismatchDeg = angles / dec.n;
  } else {
    r.residualRmsMm = r.axisMismatchDeg = std::numeric_limits<double>::quiet_NaN();  // not computed
  }
  if (!r.axisRef.point.allFinite() || !r.axisMov.point.allFinite() || !r.axisRef.direction.allFinite())
    return failed(method, Status::IllConditioned, "the least-squares system has no finite solution");
  return r;
}

}  // namespace

namespace {
// Frame i's terms of the normal equations: R^T S, R^T b and S^T b with b = d - t.
inline void frameTerms(const JointData& data, int i, Eigen::Matrix3d& RtS, Eigen::Vector3d& Rtb, Eigen::Vector3d& Stb) {
  const Eigen::Matrix3d& R = data.R[i];
  const Eigen::Matrix3d& S = data.S[i];
  const Eigen::Vector3d b = data.d[i] - data.t[i];
  RtS.noalias() = R.transpose() * S;
  Rtb.noalias() = R.transpose() * b;
  Stb.noalias() = S.transpose() * b;
}
// The sums over the selected frames, term(i, RtS, Rtb, Stb) giving frame i's: one loop for the
// terms formed as it goes and for those formed beforehand, so that both have the same bits.
template <class Terms>
NormalEquations sumTerms(const std::vector<int>& sel, Terms&& term) {
  Eigen::Matrix3d sumQ = Eigen::Matrix3d::Zero();
  Eigen::Vector3d g1 = Eigen::Vector3d::Zero(), g2 = Eigen::Vector3d::Zero();
  for (int i : sel) {
    term(i, [&](const Eigen::Matrix3d& RtS, const Eigen::Vector3d& Rtb, const Eigen::Vector3d& Stb) {
      sumQ += RtS;
      g1 += Rtb;
      g2 -= Stb;
    });
  }
  const double n = static_cast<double>(sel.size());
  NormalEquations ne;
  ne.N << n * Eigen::Matrix3d::Identity(), -sumQ, -sumQ.transpose(), n * Eigen::Matrix3d::Identity();
  ne.g << g1, g2;
  return ne;
}
}  // namespace

NormalEquations normalEquations(const JointData& data, const std::vector<int>& sel) {
  return sumTerms(sel, [&](int i, auto&& add) {
    Eigen::Matrix3d RtS;
    Eigen::Vector3d Rtb, Stb;
    frameTerms(data, i, RtS, Rtb, Stb);
    add(RtS, Rtb, Stb);
  });
}

NormalEquationTerms normalEquationTerms(const JointData& data) {
  const int n = data.size();
  NormalEquationTerms t;
  t.RtS.resize(static_cast<std::size_t>(n));
  t.Rtb.resize(static_cast<std::size_t>(n));
  t.Stb.resize(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) frameTerms(data, i, t.RtS[i], t.Rtb[i], t.Stb[i]);
  return t;
}

NormalEquations normalEquations(const NormalEquationTerms& terms, const std::vector<int>& sel) {
  return sumTerms(sel, [&](int i, auto&& add) { add(terms.RtS[i], terms.Rtb[i], terms.Stb[i]); });
}

std::vector<int> allFrames(const JointData& data) {
  std::vector<int> sel(data.frames.size());
  for (std::size_t i = 0; i < sel.size(); ++i) sel[i] = static_cast<int>(i);
  return sel;
}

namespace {
// The methods' own checks before any decomposition.
bool tooFewFrames(Method m, const std::vector<int>& sel, Result& fail) {
  if (sel.size() >= 2) return false;
  const char* who = m == Method::Sara ? "SARA needs" : m == Method::Att ? "the ATT needs" : "SCoRE needs";
  fail = failed(m, Status::TooFewFrames, std::string(who) + " at least 2 frames with both poses; " +
                                             std::to_string(sel.size()) + " available");
  return true;
}
Result scoreFromDecomposition(const JointData& data, const std::vector<int>& sel, const Decomposition& dec,
                              const EstimateOptions& o);
}  // namespace

Result sara(const JointData& data, const std::vector<int>& sel, const EstimateOptions& o) {
  Result fail;
  if (tooFewFrames(Method::Sara, sel, fail)) return fail;
  const Decomposition dec = o.stackedSvd ? decomposeStacked(data, sel, false) : decomposeNormal(data, sel);
  return axisFromDecomposition(Method::Sara, data, sel, dec, o);
}

Result sara(const JointData& data, const std::vector<int>& sel, const NormalEquationTerms& terms,
            const EstimateOptions& o) {
  Result fail;
  if (tooFewFrames(Method::Sara, sel, fail)) return fail;
  const Decomposition dec = decomposeNormal(normalEquations(terms, sel), static_cast<int>(sel.size()));
  return axisFromDecomposition(Method::Sara, data, sel, dec, o);
}

Result att(const JointData& data, const std::vector<int>& sel, const EstimateOptions& o) {
  Result fail;
  if (tooFewFrames(Method::Att, sel, fail)) return fail;
  return axisFromDecomposition(Method::Att, data, sel, decomposeStacked(data, sel, true), o);
}

Result score(const JointData& data, const std::vector<int>& sel, const EstimateOptions& o) {
  Result fail;
  if (tooFewFrames(Method::Score, sel, fail)) return fail;
  const Decomposition dec = o.stackedSvd ? decomposeStacked(data, sel, false) : decomposeNormal(data, sel);
  return scoreFromDecomposition(data, sel, dec, o);
}

Result score(const JointData& data, const std::vector<int>& sel, const NormalEquationTerms& terms,
             const EstimateOptions& o) {
  Result fail;
  if (tooFewFrames(Method::Score, sel, fail)) return fail;
  return scoreFromDecomposition(data, sel, decomposeNormal(normalEquations(terms, sel), static_cast<int>(sel.size())), o);
}

namespace {
Result scoreFromDecomposition(const JointData& data, const std::vector<int>& sel, const Decomposition& dec,
                              const EstimateOptions& o) {
  Result r;
  r.method = Method::Score;
  r.isAxis = false;
  r.framesUsed = dec.n;
  r.singularValues = dec.sigma;
  if (!(dec.sigma[4] > kNoRotationRatio * dec.sigma[0]))
    return failed(Method::Score, Status::NoRotation, "the segments do not rotate relative to each other");
  if (!(dec.sigma[5] > kSingularRatio * dec.sigma[0]))
    return failed(Method::Score, Status::IllConditioned,
                  "the motion is about a single axis, so the centre is undefined along it; use an axis method");
  const Vector6d x = solveRank(dec, 6);  // SCoRE: full rank
  r.centreRef = x.head<3>();
  r.centreMov = x.tail<3>();
  if (o.residuals) {
    double ss = 0.0;
    for (int i : sel) ss += (data.R[i] * r.centreRef + data.t[i] - data.S[i] * r.centreMov - data.d[i]).squaredNorm();
    r.residualRmsMm = std::sqrt(ss / dec.n);
  } else {
    r.residualRmsMm = std::numeric_limits<double>::quiet_NaN();  // not computed
  }
  if (!r.centreRef.allFinite() || !r.centreMov.allFinite())
    return failed(Method::Score, Status::IllConditioned, "the least-squares system has no finite solution");
  return r;
}
}  // namespace

}  // namespace jointfit
