// Suggests rigid marker clusters and the two segments of a joint from a trial, so that a user
// who drops a file gets the reference and moving segments pre-filled.
//
// Algorithm
//  1. Frames: at most `maxFrames` frames are sampled evenly over the trial (first and last
//     included). Markers visible in fewer than `minVisibleFraction` of them are left out.
//     For every pair of the remaining markers, the SD of their distance over the sampled frames
//     where both are visible (one pass of shifted sums per pair over a marker-major copy, one
//     flat M x M table, no per-pair allocation: ~15-30 ms for the 73-marker QTM files). A pair
//     needs >= 10 common frames and a common-visibility fraction >= `minVisibleFraction`, else
//     its SD is "unknown" (+inf, never rigid).
//  2a. Label groups: markers whose labels name one body part (analysis/anatomy.h: pelvis ASI/PSI/
//     SACR/S1-S3, thigh THI/FEM/..., shank TIB/SHK/LEG/..., foot, trunk, head, upper arm,
//     forearm, hand) of one side (the pelvis, trunk and head carry both) and one subject are one
//     segment: the labels decide membership, so a thigh whose skin makes its inter-marker
//     distances vary by 5-20 mm is still one cluster, and a pelvis uses all its markers. Bony
//     landmarks (the femoral epicondyles KNE/LFE/MFE/..., the humeral ELB) are left out of a
//     group that keeps >= 3 other markers: they slide under the skin with the joint angle and
//     serve as landmarks (proposeLandmarks), not as tracking markers. A group of < 3 markers is
//     no segment: its markers join the linkage below. A marker leaves a label group only when it
//     is loose: its median distance SD to the group's other markers is > 2.5 x the median pair
//     SD among those others and > 3 mm (a sacral marker on the lumbar skin); the worst goes
//     first, while >= 4 markers remain. The test uses the group's own markers only, so a thigh
//     cluster is never judged against a shank core.
//  2b. Clusters of the other markers: agglomerative grouping with complete linkage on the SD matrix: the two groups
//     whose worst pair SD is smallest are merged while that SD is below the adaptive threshold
//     thr0 = max(`maxDistanceSdMm`, 3 x noise), noise = the median over markers of their
//     second-smallest pair SD (the trial's rigid-pair noise); above thr0 and up to 8 mm a merge
//     is made only when the merged group's worst SD to every other group is >= 2.5 x its own
//     (skin artefact on a pelvis or a thigh: wider than the noise, still well apart from the
//     other segments); a refused pair is never merged. Every pair within a cluster is rigid to
//     that threshold (cached nearest neighbours, ~O(M^2) in practice).
//     Markers whose "Subject:" prefixes differ (a prefixed and an unprefixed label count as
//     different) are never merged. Clusters of < 3 markers are dropped, and so are clusters
//     that are (nearly) collinear (estimatePoses returns Status::Collinear on the sampled
//     frames; a cluster of more than 64 markers is posed on its 64 most visible ones).
//     Per-marker rigidity (pose/marker_rigidity.h, clusters of <= 16 markers): a marker that
//     moves more relative to the rigid fit of the others than the cluster's own noise explains
//     leaves the cluster (the cluster stays if >= 3 markers remain). Here no joint angle is
//     known, so only the strong rule applies; once the pair is chosen (3.), its two clusters are
//     tested again against their relative rotation angle, and markers that slide with it leave.
//     The suggestion never includes a marker that is not rigid with its cluster.
//     rigidityMm is the cluster's worst pair SD; visibleFraction the fraction of
//     sampled frames with >= 3 of its markers visible; subject the common prefix ("" if none).
//     Clusters are sorted by size (largest first), then by the first marker index.
//     Still clusters: a cluster whose markers stay within 8 mm RMS of their mean lab position
//     and whose orientation turns < 5 deg in the lab does not move: it is no body segment of the
//     joint (the upper body of a seated knee trial, a static object). Its markers go to
//     `stillMarkers`, not to `clusters`.
//  3. The pair: among clusters with visibleFraction >= minVisibleFraction and a pose, every
//     pair whose centroids (pose translations) stay within 900 mm of each other on average is
//     considered, on the sampled frames. Anatomy from the labels (analysis/anatomy.h): only
//     adjacent segments form a joint — pelvis-thigh (hip), thigh-shank (knee), shank-foot
//     (ankle), trunk-upper arm (shoulder), upper arm-forearm (elbow), forearm-hand (wrist), the
//     two limb parts of one side; a pair of two named parts that are not adjacent (the trunk and
//     a forearm, a pelvis and a shank, two thighs) is refused, and the refusals are named in the
//     message when no pair is left. An anatomical pair ranks 2 when it is of the joint and side
//     the user or the file name asks for (or none is asked), 1 otherwise; a pair with an
//     unnamed cluster ranks 0. Of an anatomical pair the reference is the proximal segment;
//     otherwise the one whose own lab orientation varies less (labRotationDeg: primary rotation
//     range of its pose rotations about their mean), the moving one is the other. Each pair gets
//       - its relative rotation range, motionRange(...).primaryDeg of the two segments' poses
//         paired as makeJointData pairs them (without the moving markers, which it does not need);
//       - a joint test: the point fixed in both segments, c_ref = Q_i c_mov + q_i in the least-
//         squares sense (ATT/SCoRE normal equations, with a weak pull, 1% of the data weight,
//         towards JointData's centroid midpoint so a hinge gets the axis point nearest it). The
//         pair is "joint-like" when it rotates > 5 deg, the RMS residual is <= maxJointResidualMm
//         and that point is within maxJointGapMm of a marker of each cluster.
//     Why the joint test: the largest relative rotation alone is often not the joint the trial
//     is about. In right_knee.c3d the thigh-foot pair rotates slightly more than the thigh-shank
//     pair (the ankle adds to the knee), and a segment that stands still (or a static block of
//     body parts that merged into one cluster because none of them moved) against a swinging
//     limb rotates as much as the limb, without sharing a joint with it (residual 100-200 mm).
//     The chosen pair: the highest anatomy rank (among pairs rotating > 5 deg), then joint-like,
//     then the largest range; ranges within 0.5 deg count as a tie, won by the pair with more
//     markers. A chosen pair that is not joint-like says so in the message. No pair above
//     5 deg => ok = false.
//     Residual against noise: the joint residual is compared with what the two clusters' own
//     deformation explains, explained = sqrt(sum over both of s^2 (1 + g^2 / rho^2)) with s the
//     cluster's worst pair SD (its skin artefact and noise), rho its RMS radius and g the lever
//     from its centroid to the joint point (translation plus rotation error carried to the
//     point). Above 3 x explained + 5 mm the two are not rigid bones turning about one joint:
//     without labels that name the joint, ok = false ("no-suggestion", several bones or both
//     legs in one cluster); with them the pair stands with a warning.
//     Then side (user, labels of the moving then the reference cluster, file name), joint
//     (user, the anatomical pair, file name), the default method (defaultMethodFor: SCoRE for a
//     hip, shoulder or wrist; SARA for a knee, ankle or elbow; with no joint named, SCoRE when
//     the hinge-or-ball reading of the pair (estimators/joint_reading.h) says ball, else SARA)
//     and, for a joint other than the hip of known side, the proposed lateral/medial landmarks
//     (proposeLandmarks). That is the functional method; the default is "fused" (the functional
//     estimate with the anatomical prediction, analysis/fusion.h) for a hip of known side whose
//     pelvis landmarks are found (analysis/prior.h) and for a knee with proposed epicondyles.
//     Confirmation: the statistics ran on the sampled frames; the two suggested clusters' worst
//     pair SD is computed again over every frame of the trial (confirmedRigidityMm, a few
//     markers x F frames: cheap), and a pair whose figure exceeds the linkage limit by half says
//     so in the message.
//  4. Bad input (no frames, < 6 markers, all NaN, inconsistent sizes, > 1000 usable markers)
//     gives ok = false with a specific message; never throws.
//
// Subject prefix: as the readers' Recording::subjects, the text before the first ':' of a
// label when both it and the rest are non-empty ("Daphnee:RSHO" -> "Daphnee").
#pragma once
#include <string>
#include <vector>

#include "analysis/anatomy.h"
#include "estimators/result.h"
#include "trial/trial.h"

namespace jointfit {

struct Cluster {
  std::vector<int> markers;        // marker indices, ascending
  double rigidityMm;               // the largest SD over frames of a pairwise distance within the cluster (mm)
  double visibleFraction;          // fraction of frames where >= 3 of its markers are visible
  std::string subject;             // common "Subject:" prefix of its labels, or ""
  double labRotationDeg = 0;       // rotation range of the cluster's own orientation in the lab (deg)
  double labMotionMm = 0;          // RMS distance of its markers from their mean lab position (mm)
  BodyPart part = BodyPart::Other; // body part its labels name (analysis/anatomy.h)
  Side side = Side::Unknown;       // side its labels name
  double confirmedRigidityMm = 0;  // the suggested pair only: its worst pair SD over every frame of the trial (mm)
  bool labelled = false;           // a label group (2a.): its labels name one body part
};

struct SegmentSuggestion {
  bool ok = false;
  std::string message;             // why no suggestion when !ok (e.g. "fewer than 6 markers", "no two rigid clusters found")
  std::vector<Cluster> clusters;   // every rigid cluster found (>= 3 markers), largest first
  int reference = -1, moving = -1; // indices into clusters of the suggested pair
  double relativeRomDeg = 0;       // relative rotation range of that pair
  int sampledFrames = 0;           // frames the statistics used
  bool jointLike = false;          // the pair passed the joint test (see above)
  double jointResidualMm = 0;      // RMS residual of the point fixed in both segments (mm)
  double explainedResidualMm = 0;  // what the two clusters' own deformation explains of it (3.)
  std::vector<std::string> warnings;  // said of the suggested pair (an implausible residual)
  double jointGapMm = 0;           // larger of the distances from that point to each cluster's nearest marker (mm)
  double thresholdMm = 0;          // the adaptive linkage threshold for a pair at zero distance (see 2.)
  double noiseMm = 0;              // the trial's rigid-pair noise level (median second-nearest SD, mm)
  std::vector<int> stillMarkers;   // markers of still clusters (see 2.), ascending; not in `clusters`
  bool anatomical = false;         // the pair's labels name pelvis -> thigh or thigh -> shank
  Side side = Side::Unknown;       // from the pair's labels, else the file name
  std::string sideSource;          // "labels", "file-name", ""
  JointName joint = JointName::Unknown;  // from the pair's labels, else the file name
  std::string jointSource;         // "labels", "file-name", ""
  std::string defaultMethod;       // "fused" (a hip or knee whose landmarks are found), else functionalMethod
  std::string functionalMethod;    // "score" (hip, shoulder, wrist or ball-like motion) or "sara" (knee, ankle, elbow, hinge or unclear)
  std::vector<int> landmarks;      // proposed lateral/medial landmarks of a knee (proposeLandmarks), or empty
};

struct SegmentOptions {
  double maxDistanceSdMm = 3.0;    // a marker pair is "rigid" when its distance varies less than this (SD over frames)
  int maxFrames = 600;             // frames sampled evenly for the statistics
  double minVisibleFraction = 0.5;
  double maxJointResidualMm = 15.0; // joint test: RMS residual of the common point
  double maxJointGapMm = 300.0;     // joint test: common point to the nearest marker of each cluster
  std::string fileName;             // side and joint named in it (analysis/anatomy.h), when labels do not say
  Side side = Side::Unknown;        // the user's side: prefers a pair of this side
  JointName joint = JointName::Unknown;  // the user's joint: prefers a pair of this joint
};

SegmentSuggestion suggestSegments(const Trial& trial, const SegmentOptions& options = {});

/// The default method of a named joint: "score" for a ball-like joint (hip, shoulder, wrist),
/// "sara" for a hinge-like one (knee, ankle, elbow), "" for an unknown joint.
std::string defaultMethodFor(JointName joint);

/// The functional method when none is asked for: defaultMethodFor(joint) for a named joint, else
/// by the hinge-or-ball reading of the motion (joint_reading.h; readingValid false: no reading):
/// "score" for a ball-like motion, "sara" otherwise. reason: the joint's name, or the motion's.
struct MethodChoice {
  std::string method;
  std::string reason;
};
MethodChoice functionalMethodFor(JointName joint, bool readingValid, JointKind kind);

/// The subject prefix of a label ("Daphnee:RSHO" -> "Daphnee"), or "".
std::string labelSubject(const std::string& label);

}  // namespace jointfit
