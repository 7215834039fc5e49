// Anatomical meaning of a functional result: which side, which joint, which way the axis points,
// and where on the axis the joint centre is.
//
// Labels. A marker label is read (case-insensitively, after its "Subject:" prefix) as an
// optional side prefix, "L"/"R" (optionally followed by '_' or '.') or "LEFT"/"RIGHT", and a
// stem. The stem's start names the body part (Plug-in Gait, CAST/IOR, QTM and common lab sets):
//   pelvis  ASI ASIS PSI PSIS SACR SAC VSAC PELV ILC S1 S2 S3
//   thigh   THI THIGH FEM GT TRO, and the femoral epicondyles KNE KNEE LFE MFE FE LEPI MEPI
//           LFC MFC FLE FME
//   shank   TIB SHK SHA(NK) SHIN LEG ATT TT ANK LM MM SPH (the malleoli move with the shank)
//   foot    TOE HEE HEEL MT NAV CAL FOOT
//   trunk   C7 T8 T10 T12 CLAV STRN STR STERN XIP SUP BAK SHO ACR (the acromion moves with the
//           shoulder girdle, tracked with the thorax in Plug-in Gait)
//   head    HD FHD BHD HEAD
//   upper arm  UPA HUM UARM ELB (the humeral epicondyles move with the humerus)
//   forearm FRA FRM FARM FORE WRA WRB WRI WRS RAD ULN (the wrist markers sit on the radius and ulna)
//   hand    FIN HAND MCP
// and two-letter segment codes followed by a number (LTH1 thigh, LSK1/SH1 shank, RFT1 foot, PV1
// pelvis, RTA1 trunk, RAR1/UA1 upper arm, RFA1 forearm, HD1 head, HA1 hand).
// Anything else is "other" (a label without a pattern).
//
// Landmark stems: the epicondyles (KNE, LFE, MFE, LEPI, MEPI, ...) and the humeral epicondyles
// (ELB, ...) are bony landmarks; a segment with >= 3 other markers tracks on those and keeps the
// landmarks for the axis (isLandmarkStem).
//
// Adjacent parts and their joint (adjacentJoint): pelvis-thigh hip, thigh-shank knee,
// shank-foot ankle, trunk-upper arm shoulder, upper arm-forearm elbow, forearm-hand wrist.
// Any other pair of named parts is no joint (the trunk and a forearm, a pelvis and a shank).
//
// Side. From the user; else from the labels of the two segments (the moving segment's side
// prefixes first: a pelvis carries both sides, the thigh one); else from the file name
// (`*func_rknee*`, `right_knee`, `LeftBigCircle`: a side word or an L/R letter in front of
// "knee"/"hip"). The source is reported ("user", "labels", "file-name").
//
// Joint. From the user; else from the body parts of the two segments (pelvis -> thigh: hip,
// thigh -> shank: knee); else from the file name ("knee", "hip").
//
// Direction convention (ISB, Wu et al. 2002; Grood & Suntay 1983): an axis is signed so that it
// points to the subject's right, for both sides ("subject-right"). The subject's right in the
// reference segment's frame is taken, in this order, from
//   1. "epicondyles": a lateral/medial landmark pair (the landmarks given, or the proposed ones:
//      LFE/MFE, KNE/KNEM, LEPI/MEPI, KNEEOUT/KNEEIN, ...) of a side-known joint: lateral minus
//      medial is the subject's right for a right joint, its opposite for a left one;
//   2. "bilateral-markers": every pair of labels with the same stem on both sides (RASI/LASI,
//      RKNE/LKNE, ...): the mean of right minus left marker (no side needed);
//   3. "midline": markers whose labels have no side prefix (C7, STRN, SACR, ...): the joint's
//      point minus their centroid is lateral; the subject's right for a right joint.
// Each is the mean, over the analysed frames where the markers are visible, of the lab vector
// carried into the reference frame by that frame's pose. If none applies, or the axis is within
// kMinLateralCosine of perpendicular to that direction, the old rule stays: the largest
// component of the direction in the reference frame is positive ("largest-component").
//
// Centre on the axis by landmark: the point of the axis (reference frame) nearest the mean, over
// frames, of the landmarks' midpoint (one landmark: the landmark) carried into the reference
// frame; the same in the moving frame. Without landmarks the estimator's point (nearest the
// midpoint of the two cluster centroids) stays.
#pragma once
#include <string>
#include <vector>

#include "trial/trial.h"

namespace jointfit {

enum class Side { Unknown, Left, Right };
enum class JointName { Unknown, Knee, Hip, Ankle, Shoulder, Elbow, Wrist };
enum class BodyPart { Other, Pelvis, Thigh, Shank, Foot, Trunk, Head, UpperArm, Forearm, Hand };
constexpr int kBodyPartCount = 10;

const char* sideName(Side s);         ///< "left", "right", "" (unknown)
const char* jointName(JointName j);   ///< "knee", "hip", "ankle", "shoulder", "elbow", "wrist", ""
const char* bodyPartName(BodyPart p); ///< "pelvis", "thigh", ..., "upper-arm", "other"
bool sideFromName(const std::string& name, Side& s);        ///< "left" | "right"
bool jointFromName(const std::string& name, JointName& j);  ///< "knee" | "hip" | "ankle" | ...
/// The joint between two named parts when they are adjacent (in either order), else Unknown;
/// proximal is set to whether `a` is the proximal one.
JointName adjacentJoint(BodyPart a, BodyPart b, bool& aProximal);
/// Whether the joint is one the body carries on each side (every joint above; Unknown: false).
inline bool isSidedJoint(JointName j) { return j != JointName::Unknown; }
/// A bony landmark's stem (epicondyles of the femur or the humerus; see above).
bool isLandmarkStem(const std::string& stem);

struct LabelReading {
  Side side = Side::Unknown;
  std::string stem;          ///< upper case, without subject and side prefixes ("RTHI1" -> "THI1")
  BodyPart part = BodyPart::Other;
};
LabelReading readLabel(const std::string& label);

/// Side and joint named by a file name ("Test_func_rknee.c3d" -> right, knee); Unknown if none.
Side sideFromFileName(const std::string& fileName);
JointName jointFromFileName(const std::string& fileName);

/// The majority side prefix of these markers' labels (Unknown on a tie or none).
Side sideOfMarkers(const Trial& trial, const std::vector<int>& markers);
/// The majority body part of these markers' labels (Other when none is named).
BodyPart partOfMarkers(const Trial& trial, const std::vector<int>& markers);

/// A lateral/medial landmark pair of this side (or unprefixed), e.g. RLFE/RMFE, RKNE/RKNEM,
/// LEPI/MEPI, RKneeOut/RKneeIn: {lateral, medial} marker indices, or empty.
std::vector<int> proposeLandmarks(const Trial& trial, Side side);

/// What the user or the suggestion asks for (AnalysisRequest::anatomy).
struct AnatomyRequest {
  Side side = Side::Unknown;            ///< Unknown: from the labels or the file name
  JointName joint = JointName::Unknown; ///< Unknown: from the segments' labels or the file name
  std::string fileName;                 ///< for the side/joint in the name
  std::vector<int> landmarks;           ///< 0, 1 or 2 marker indices; empty: proposed ones if any
  bool proposeLandmarks = true;         ///< use proposeLandmarks() when none are given
};

/// What was applied to the results (the same for every method of one analysis).
struct AnatomyApplied {
  Side side = Side::Unknown;
  std::string sideSource;               ///< "user", "labels", "file-name", "" (unknown)
  JointName joint = JointName::Unknown;
  std::string jointSource;              ///< "user", "labels", "file-name", ""
  std::vector<int> centreLandmarks;     ///< landmarks that placed the axis point (empty: fallback rule)
  std::string directionConvention;      ///< "subject-right" or "largest-component"
  std::string subjectRightFrom;         ///< "epicondyles", "bilateral-markers", "midline", ""
  std::string note;                     ///< why the old rule was used, in words ("" when subject-right)
};

constexpr double kMinLateralCosine = 0.17;  ///< cos 80 deg: an axis closer to perpendicular is not signed by side

/// The side the user or the segments' labels (the moving segment's first) or the file name give
/// (source: "user", "labels", "file-name", "" when none), as applyAnatomy reads it.
Side namedSide(const Trial& trial, const std::vector<int>& reference, const std::vector<int>& moving,
               const AnatomyRequest& request, std::string* source = nullptr);

/// The joint the user or the segments' labels or the file name name (source: "user", "labels",
/// "file-name", "" when none), as applyAnatomy reads it.
JointName namedJoint(const Trial& trial, const std::vector<int>& reference, const std::vector<int>& moving,
                     const AnatomyRequest& request, std::string* source = nullptr);

struct Analysis;
/// Side, joint, sign convention and landmark centre for every output of `a` (analysis.cpp
/// calls it after the estimates; the lab axes are placed again from the signed local axes).
AnatomyApplied applyAnatomy(const Trial& trial, const std::vector<int>& reference, const std::vector<int>& moving,
                            const AnatomyRequest& request, Analysis& a);

}  // namespace jointfit
