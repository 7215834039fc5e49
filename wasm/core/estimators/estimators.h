// Every estimator of the survey (Ehrig et al. 2007) plus SCoRE and sphere fits.
//
// Each takes the JointData and `sel`, the indices of the frames to use (into data.frames;
// repeats allowed, which is how the bootstrap resamples), and returns a Result. The axis or
// centre is given in both local frames; labAxisAt / labCentreAt place it in the lab.
#pragma once
#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "estimators/joint_data.h"
#include "estimators/result.h"

namespace jointfit {

/// Where the iterative axis fits start: both the algebraic fit and the SARA line, keeping the
/// lower cost (Best), or one of them only (Algebraic reproduces the single start of earlier versions).
enum class FitStart { Best, Algebraic, Sara };
const char* fitStartName(FitStart f);  ///< "best", "algebraic", "sara"
bool fitStartFromName(const std::string& name, FitStart& f);
/// The origin of each pair axis's "point nearest the origin" that the Schwartz averages average
/// (helical.cpp): the joint-centre estimate (the SARA line's point nearest the cluster midpoint,
/// the least-squares point fixed in both segments, Eq. 1), the cluster midpoint itself
/// (JointData::jointRef), the reference cluster's centroid (the reference frame's origin, the
/// choice of earlier versions), or the moving cluster's centroid (its mean position in reference
/// coordinates).
enum class SchwartzOrigin { Joint, Midpoint, ReferenceCentroid, MovingCentroid };
const char* schwartzOriginName(SchwartzOrigin s);  ///< "joint", "midpoint", "reference-centroid", "moving-centroid"
bool schwartzOriginFromName(const std::string& name, SchwartzOrigin& s);
/// How much skin artefact that follows the joint angle the expected error adds as a stated prior
/// (analysis/accuracy.h): none, the literature's typical ratio to the artefact the trial shows, or
/// a high one.
enum class ArtefactPrior { None, Typical, High };
const char* artefactPriorName(ArtefactPrior a);  ///< "none", "typical", "high"
bool artefactPriorFromName(const std::string& name, ArtefactPrior& a);

struct EstimateOptions {
  // Frame-pair methods (mean helical axis, Schwartz).
  double minPairAngleDeg = 2.0;   ///< pairs rotating less than this are skipped
  int maxPairs = 20000;           ///< above this many pairs, a seeded sample of pairs is used
  std::uint64_t pairSeed = 1;
  SchwartzOrigin schwartzOrigin = SchwartzOrigin::Joint;
  // Iterative fits (geometric axis, cylinder, geometric sphere).
  int maxIterations = 200;
  double relativeTolerance = 1e-12;  ///< stop when the relative cost decrease is below this
  FitStart fitStart = FitStart::Best;  ///< geometric and cylinder axis fits
  // SARA / SCoRE / ATT solved through the 6x6 normal matrix (default) or the SVD of the
  // stacked 3n x 6 system.
  bool stackedSvd = false;
  // Warnings.
  double warnRomDeg = 20.0;        ///< paper Figs. 3-4: errors rise fast below this RoM
  // The hinge-or-ball reading (joint_reading.h) decides Status::NotHinge and its warnings.
  double farFromJointMm = 300.0;   ///< warn when the axis/centre is this far from the segments' midpoint
  // Uncertainty.
  int bootstrap = 0;               ///< resamples (0: none)
  std::uint64_t bootstrapSeed = 1;
  BootstrapMode bootstrapMode = BootstrapMode::Block;
  int bootstrapBlockLength = 0;    ///< block mode: frames per block; 0 chooses it (block_bootstrap.h)
  // Simulated accuracy (analysis/accuracy.h; run by analyse(), which has the markers).
  int accuracy = 0;                ///< simulated trials (0: none)
  std::uint64_t accuracySeed = 1;
  /// The angle-locked rigid cluster motion added to the simulated trials (accuracy.h).
  ArtefactPrior artefactPrior = ArtefactPrior::Typical;
  // The fit's own residual figures (Result::residualRmsMm, axisMismatchDeg). Where they take a
  // pass over the frames or pairs of their own (SARA, ATT, SCoRE, Schwartz), false skips it and
  // leaves them NaN: for callers that read only the axis or the centre (the bootstrap's resamples,
  // the expected error's virtual trials, the grid's trials). The other methods' residuals come
  // with the fit and are always given.
  bool residuals = true;
};

std::vector<int> allFrames(const JointData& data);

// Transformation techniques (docs/methods.md §2).
/// The normal equations of Eq. (2) over the selected frames, A^T A x = A^T b with x = (c1; c2):
///   N = [ n I, -sum R_i^T S_i ; -sum S_i^T R_i, n I ],  g = [ sum R_i^T (d_i - t_i) ; -sum S_i^T (d_i - t_i) ],
/// accumulated in one pass. SARA and SCoRE decompose it (transformation.cpp); the segment
/// suggestion solves it, regularised, for the point fixed in both segments.
struct NormalEquations {
  Eigen::Matrix<double, 6, 6> N;
  Eigen::Matrix<double, 6, 1> g;
};
NormalEquations normalEquations(const JointData& data, const std::vector<int>& sel);
/// Every frame's terms of those sums, R_i^T S_i, R_i^T (d_i - t_i) and S_i^T (d_i - t_i), formed
/// once for callers that sum them over many selections of frames (the bootstrap's resamples):
/// a selection's sums then take 15 additions a frame, where forming the terms takes 45
/// multiplications, and they have the bits of normalEquations(data, sel).
struct NormalEquationTerms {
  std::vector<Eigen::Matrix3d> RtS;
  std::vector<Eigen::Vector3d> Rtb, Stb;
};
NormalEquationTerms normalEquationTerms(const JointData& data);
NormalEquations normalEquations(const NormalEquationTerms& terms, const std::vector<int>& sel);
Result sara(const JointData& data, const std::vector<int>& sel, const EstimateOptions& o = {});
Result att(const JointData& data, const std::vector<int>& sel, const EstimateOptions& o = {});
Result score(const JointData& data, const std::vector<int>& sel, const EstimateOptions& o = {});
/// SARA and SCoRE on the normal equations' terms formed beforehand (normalEquationTerms(data)):
/// the same results as sara(data, sel, o) and score(data, sel, o) without o.stackedSvd.
Result sara(const JointData& data, const std::vector<int>& sel, const NormalEquationTerms& terms,
            const EstimateOptions& o);
Result score(const JointData& data, const std::vector<int>& sel, const NormalEquationTerms& terms,
             const EstimateOptions& o);
Result meanHelicalAxis(const JointData& data, const std::vector<int>& sel, bool weighted,
                       const EstimateOptions& o = {});
enum class Averaging { Mean, Median, Mode };
Result schwartz(const JointData& data, const std::vector<int>& sel, Averaging averaging,
                const EstimateOptions& o = {});

/// The finite helical axes of the frame pairs (see helical.cpp), computed once and shared by
/// the mean helical axis and the Schwartz averages when several of them run on the same frames.
struct HelicalAxis {
  Eigen::Vector3d n, s;  ///< direction, and the axis point nearest the origin (reference frame)
  double sinHalf2;       ///< sin^2(theta / 2)
};
/// Sums over the pairs' axes for one weighting w (sin^2(theta/2), or 1): what the mean helical
/// axis needs, accumulated as the pairs are formed (in pair order) so that no method has to pass
/// over the pairs again for them.
struct HelicalSums {
  Eigen::Matrix3d nn = Eigen::Matrix3d::Zero();  ///< sum w n n^T (its principal eigenvector is the direction)
  Eigen::Matrix3d P = Eigen::Matrix3d::Zero();   ///< sum w (I - n n^T)
  Eigen::Vector3d v = Eigen::Vector3d::Zero();   ///< sum w (I - n n^T) s
  double s2 = 0;                                 ///< sum w |s|^2
  double w = 0;                                  ///< sum w
};
struct HelicalPairs {
  /// The pairs at or above the minimum angle as a structure of arrays (the averages read one
  /// component at a time): column c of pair k is at columns[c * stride + k], c = 0..2 the
  /// direction n, 3..5 the point s, 6 sin^2(theta/2); k < size(). stride >= size() (the storage
  /// is kept when the same object is filled again, see helicalPairs).
  enum Column { Nx, Ny, Nz, Sx, Sy, Sz, SinHalf2, kColumns };
  std::vector<double> columns;
  std::size_t stride = 0, count = 0;
  std::size_t size() const { return count; }
  bool empty() const { return count == 0; }
  const double* column(int c) const { return columns.data() + static_cast<std::size_t>(c) * stride; }
  HelicalAxis axis(std::size_t k) const {
    return {Eigen::Vector3d(column(Nx)[k], column(Ny)[k], column(Nz)[k]),
            Eigen::Vector3d(column(Sx)[k], column(Sy)[k], column(Sz)[k]), column(SinHalf2)[k]};
  }
  long long considered = 0;       ///< pairs formed (all, or the seeded sample)
  double minPairAngleDeg = 0;
  HelicalSums weighted, unweighted;  ///< w = sin^2(theta/2), w = 1
  /// Origin (reference frame) of the points the Schwartz averages average: each pair axis's
  /// point nearest it (EstimateOptions::schwartzOrigin; see schwartzOriginPoint).
  Eigen::Vector3d schwartzOrigin = Eigen::Vector3d::Zero();
};
/// The point EstimateOptions::schwartzOrigin names, in reference coordinates, for the selected
/// frames. `sara`, when given, is SARA on the same data, frames and options (the joint origin's
/// line; else it is solved here when the origin needs it).
Eigen::Vector3d schwartzOriginPoint(const JointData& data, const std::vector<int>& sel, const EstimateOptions& o,
                                    const Result* sara = nullptr);
HelicalPairs helicalPairs(const JointData& data, const std::vector<int>& sel, const EstimateOptions& o);
/// The same into `out`, reusing its storage (the grid fills one object per trial); `sara` as for
/// schwartzOriginPoint.
void helicalPairs(const JointData& data, const std::vector<int>& sel, const EstimateOptions& o, HelicalPairs& out,
                  const Result* sara = nullptr);
Result meanHelicalAxis(const JointData& data, const std::vector<int>& sel, const HelicalPairs& pairs, bool weighted);
Result schwartz(const JointData& data, const std::vector<int>& sel, const HelicalPairs& pairs, Averaging averaging,
                bool residuals = true);
/// Mean, median and mode at once (shared sign alignment and component arrays). residuals = false
/// skips residualRmsMm (left NaN, as EstimateOptions::residuals; a pass over all pairs per average),
/// which no other field depends on.
std::array<Result, 3> schwartzAll(const JointData& data, const std::vector<int>& sel, const HelicalPairs& pairs,
                                  bool residuals = true);

// Fitting techniques (docs/methods.md §3).
Result algebraicAxisFit(const JointData& data, const std::vector<int>& sel, const EstimateOptions& o = {});
Result geometricAxisFit(const JointData& data, const std::vector<int>& sel, const EstimateOptions& o = {});
Result cylinderAxisFit(const JointData& data, const std::vector<int>& sel, const EstimateOptions& o = {});
/// The algebraic, geometric and cylinder fits at once, each as its own function gives it, with the
/// samples gathered and the algebraic axis (the iterative fits' first start) solved once; `sara`,
/// when given, is SARA on the same data, frames and options (the iterative fits' other start).
std::array<Result, 3> axisFits(const JointData& data, const std::vector<int>& sel, const EstimateOptions& o,
                               const Result* sara = nullptr);
Result sphereFitAlgebraic(const JointData& data, const std::vector<int>& sel, const EstimateOptions& o = {});
Result sphereFitBiasCompensated(const JointData& data, const std::vector<int>& sel, const EstimateOptions& o = {});
Result sphereFitGeometric(const JointData& data, const std::vector<int>& sel, const EstimateOptions& o = {});

/// Runs `method` on the selected frames (no bootstrap, no warnings).
Result runMethod(Method method, const JointData& data, const std::vector<int>& sel, const EstimateOptions& o);

/// The seeded bootstrap: o.bootstrap resamples, each re-estimated; the 95th percentiles of the
/// direction angle and of the point (or centre) distance to `r`. Block mode (default) draws
/// circular blocks of frames (block_bootstrap.h; length o.bootstrapBlockLength or the automatic
/// one); Frames mode draws single frames with replacement.
BootstrapSummary bootstrapResult(Method method, const JointData& data, const Result& r, const EstimateOptions& o);

/// What estimate() adds to every method's result that depends on the joint data only: the range
/// of motion and the hinge-or-ball reading (joint_reading.h). One per JointData, shared by the
/// methods run on it (analyse() computes it once for all of them).
struct JointMotion {
  MotionRange range;
  JointReading reading;
};
JointMotion describeMotion(const JointData& data);

/// Runs `method` on all frames, adds RoM and warnings, and the bootstrap if o.bootstrap > 0.
Result estimate(Method method, const JointData& data, const JointMotion& motion, const EstimateOptions& o = {});
/// The same, describing the motion first (describeMotion).
Result estimate(Method method, const JointData& data, const EstimateOptions& o = {});

/// The axis in the lab at used frame i, attached to the reference segment: direction R_i a_ref,
/// through R_i p_ref + t_i, slid along the axis to the point nearest that frame's midpoint of
/// the two cluster centroids.
Line labAxisAt(const Result& r, const JointData& data, int i, const Eigen::Vector3d& midpointLab);
Eigen::Vector3d labCentreAt(const Result& r, const JointData& data, int i);

}  // namespace jointfit
