// Plausibility: does a result look like a joint of two rigid bones, where anatomy puts it? Each
// finding is a warning that names the likely cause, so that a wrong segment or a loose marker is
// never a silent "ok" (the numbers can be exact and the clinical answer still wrong).
//
//  1. Residual against deformation. A point fixed in two rigid bodies has a residual only from
//     the markers' motion relative to their bones. A cluster whose worst pair distance SD is s
//     (its skin artefact and noise together) moves a point at lever g from its centroid by about
//     s (translation) and s g / rho (rotation; rho the cluster's RMS radius), so the two clusters
//     explain
//       explained = sqrt(sum over both of s^2 (1 + g^2 / rho^2)).
//     A residual above kResidualFactor x explained + kResidualFloorMm says the two segments do
//     not turn about one point: one of them is not one bone (a thigh and a shank together across
//     a bending knee), or a marker is loose. Applies to SARA, the ATT and SCoRE, whose residual is
//     that of the common point (or axis point).
//  2. A hip centre far from the pelvis: the distance to the Harrington et al. 2007 prediction
//     (analysis/prior.h) above kHipFromPredictionMm. The regression's 3-D error against imaging
//     is about 10-15 mm RMS in adults (Sangeux et al. 2014; Kainz et al. 2015), so 30 mm is
//     beyond its 99 % level (a 3-D Gaussian of 12 mm RMS: 99 % within 23.5 mm) with the
//     functional estimate's own error on top.
//  3. A knee axis far from the epicondyles: the distance from the epicondyles' midpoint to the
//     axis above kKneeAxisFromEpicondylesMm, or the angle to the transepicondylar line above
//     kKneeAxisAngleDeg (the two differ by a few degrees, Churchill et al. 1998; palpation varies
//     6-21 mm RMS, Della Croce et al. 1999).
#pragma once
#include <string>
#include <vector>

#include "analysis/analysis.h"
#include "trial/trial.h"

namespace jointfit {

constexpr double kResidualFactor = 3.0;
constexpr double kResidualFloorMm = 5.0;
constexpr double kHipFromPredictionMm = 30.0;
constexpr double kKneeAxisFromEpicondylesMm = 30.0;
constexpr double kKneeAxisAngleDeg = 30.0;

/// What one cluster's deformation explains of a joint residual at `point` (its local frame):
/// s^2 (1 + g^2 / rho^2), s = deformationMm (worst pair SD), from the cluster's shape.
double explainedResidualTerm(const Eigen::Matrix3Xd& shapeLocal, double deformationMm, const Eigen::Vector3d& point);

/// The worst SD over frames [first, last] of the distance between two of these markers (mm).
double worstDistanceSd(const Trial& trial, const std::vector<int>& markers, int first, int last);

/// SD over frames [first, last] of the distance between markers a and b (mm; 0 with < 2 frames).
double distanceSd(const Trial& trial, int a, int b, int first, int last);

/// A marker the per-marker test names non-rigid (pose/marker_rigidity.h) in a segment of >= 4
/// markers is rigid with it after all when its median distance SD to the rigid core's markers is
/// at most kLooseFactor times the median pair SD within that core (the rule of the segment
/// suggestion's label groups, analysis/segments.h): the segment's skin deforms as a
/// whole (the Test_func pelvis: S3 and LPSI against LASI, RASI, RPSI), and the marker moves with
/// it. A sliding marker (an epicondyle on the thigh: 11 mm against 0.6 mm) stays non-rigid.
constexpr double kLooseFactor = 2.5;
void keepMarkersThatDeformWithTheSegment(const Trial& trial, int first, int last, ClusterRigidity& rigidity);

/// Adds the findings above to every successful output of `a` (Result::plausibility and its
/// warnings). Called by analyse() after the anatomy is applied.
void addPlausibilityFindings(const Trial& trial, const AnalysisRequest& q, Analysis& a);

}  // namespace jointfit
