// Per-marker rigidity: is each marker of a cluster rigid with the others?
//
// A segment's pose assumes its markers form a rigid body. Skin markers over bony landmarks
// (knee epicondyles, malleoli) slide with the joint angle and bend the pose, and with it every
// axis or centre; the frame-level flags of estimatePoses (label swaps, jumps) do not see a
// smooth slide. This module measures, for every marker, its motion relative to a rigid fit of
// the cluster's other markers, and names the markers that move more than the cluster's own
// noise explains.
//
// Algorithm (markers of one cluster, frames [first, last]):
//  1. The rigid core starts as the least-deforming non-collinear triple: the one whose worst
//     pairwise distance SD over frames is smallest (complete linkage on three markers).
//  2. Growth: every other marker is expressed in the core's local frame at each frame,
//     p_f = R_f^T (x_f - t_f) (core poses from estimatePoses), and its RMS displacement about
//     its mean position is compared with what a rigid marker would show from the cluster's
//     noise alone (below). The candidate with the smallest ratio joins the core if it passes
//     the rule; growth stops at the first candidate that fails, and every marker still outside
//     is reported relative to that final core ("RKNE moves 9.8 mm RMS relative to RTHI,RTHIB,
//     RTHID").
//  3. Cores of >= 4 markers: each core marker is re-tested leave-one-out (against the core
//     without it). Cores of 3 markers: the triangle test (below) on the core itself.
//
// Noise model and expected RMS (isotropic, independent noise of SD sigma per coordinate):
//   sigma^2 = sum_f sum_k r_fk^2 / sum_f (3 n - 6)  from the core's own fit residuals r
//   (n core markers, 6 pose parameters per frame), and for a rigid marker at p (core frame,
//   centroid at the origin)
//     E|p_f - mean p|^2 = sigma^2 (3 + 3/n + tr([p]x J^-1 [p]x^T)),   J = sum_k (|a_k|^2 I - a_k a_k^T):
//   its own noise, the translation error of the core's centroid, and the rotation error of the
//   core (covariance sigma^2 J^-1, the first-order error of the least-squares pose) carried to p.
//
// The rule (relative to the cluster's own noise, not a fixed number of mm). With
//   ratio  = rms / expectedRms,
//   motion = sqrt(max(0, rms^2 - expectedRms^2))  (the noise-corrected RMS motion, mm),
//   angleR2 = fraction of the displacement variance explained by a cubic polynomial of the
//             joint angle (least squares per coordinate; NaN when no angle is given),
// a marker is not rigid when motion >= minMotionMm (an absolute floor: sub-millimetre jitter
// is never flagged) and either ratio >= strongRatio (far more motion than the noise, whatever
// drives it) or ratio >= ratio and angleR2 >= minAngleR2 (clearly more than noise, and it
// follows the joint angle: sliding skin). A marker that is merely noisier than its neighbours
// has a small angleR2 and is only flagged when it is strongly so.
//
// Three markers (what can and cannot be identified): the pose of two markers leaves the
// rotation about their line free, so the third marker cannot be placed in their frame. What
// is identifiable is the triangle's three distances. A marker c sliding relative to a and b
// changes d_ac and d_bc while d_ab stays constant; from the three distances c's position in
// the plane through a and b is known (x along a->b, r away from the line), and its RMS
// displacement in (x, r) is its identifiable motion. The noise comes from the third distance,
// sigma^2 = var(d_ab) / 2. That noise comes from one distance, the steadiest, so it is biased
// low and blind to skin motion across that pair; and real skin motion follows the joint angle
// too. A three-marker cluster's marker is therefore named only when rms >= triangleRatio x
// expected (and motion >= minMotionMm). In a larger cluster whose rigid core stayed at three,
// the core's three are the reference and are reported, not judged. Not identifiable: motion of c on the circle about the line ab (it
// keeps both distances), and a common motion of all three (a rigid motion). When two of the
// three slide, no distance is constant and the test cannot say which; it then names none.
#pragma once
#include <string>
#include <vector>

#include "pose/pose.h"
#include "trial/trial.h"

namespace jointfit {

struct MarkerRigidityOptions {
  double minMotionMm = 1.0;  ///< absolute floor on the noise-corrected motion (mm)
  double ratio = 1.5;        ///< rms / expected when the motion follows the joint angle
  double minAngleR2 = 0.5;   ///< ... and at least this fraction of it is explained by the angle
  double strongRatio = 3.0;  ///< rms / expected that is flagged whatever drives it
  double triangleRatio = 8.0; ///< three-marker clusters: rms / expected (noise from one distance)
  PoseOptions pose;          ///< for the core poses
  /// A longer frame range is assessed on this many of its frames, evenly spaced (the figures
  /// are RMS and R^2 over frames, which a few thousand estimate well; the cost of the core
  /// poses no longer grows with the trial). MarkerMotion::frames counts the frames used.
  int maxFrames = 2000;
  /// Frames that build each core's reference shape (PoseOptions::maxShapeFrames, at most). The
  /// test needs the shape only to pose the core: an error in it is a fixed offset in the core's
  /// frame, which the RMS about the mean does not see; it inflates the noise estimate slightly
  /// (at 100 frames by at most about 1 %, in the smallest cores). The growth and leave-one-out
  /// cores are many (18 for 10 markers), and on a short range the shape's 3 passes over 500
  /// frames cost more than the poses (the segment suggestion tests every cluster on 600 frames).
  int coreShapeFrames = 100;
};

struct MarkerMotion {
  int marker = -1;                ///< trial index
  std::vector<int> relativeTo;    ///< trial indices of the markers it was measured against
  bool triangle = false;          ///< measured by the three-marker distance test (2 of 3 components)
  int frames = 0;                 ///< frames used
  double rmsMm = 0;               ///< RMS displacement about its mean position relative to the others
  double expectedRmsMm = 0;       ///< what a rigid marker would show from the cluster's noise
  double motionMm = 0;            ///< noise-corrected RMS motion, sqrt(max(0, rms^2 - expected^2))
  double angleR2 = 0;             ///< fraction explained by a cubic in the joint angle; NaN without angle
  bool rigid = true;
};

struct ClusterRigidity {
  bool assessed = false;          ///< false: fewer than 3 markers, too few frames, or collinear
  std::string message;            ///< why not assessed
  double noiseMm = 0;             ///< per-coordinate noise SD estimated from the rigid core's fit
  std::vector<int> core;          ///< trial indices judged rigid with each other
  std::vector<MarkerMotion> markers;  ///< one per marker of the cluster, in the cluster's order
  std::vector<int> nonRigid;      ///< trial indices of the markers that are not rigid
};

/// Per-marker rigidity of the cluster `markers` over trial frames [first, last]. angleDeg, when
/// not null, has one entry per trial frame (NaN where there is none): the joint angle the
/// displacements are regressed on (motionRange(...).angleDeg mapped to trial frames).
ClusterRigidity assessMarkerRigidity(const Trial& trial, const std::vector<int>& markers, int first, int last,
                                     const std::vector<double>* angleDeg = nullptr,
                                     const MarkerRigidityOptions& options = {});

/// "RKNE moves 9.8 mm RMS relative to RTHI,RTHIB,RTHID (86% follows the joint angle)".
std::string nonRigidWarning(const Trial& trial, const MarkerMotion& m);

}  // namespace jointfit
