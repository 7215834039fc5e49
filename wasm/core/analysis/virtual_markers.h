// Virtual markers: a functional joint result as points a lab pipeline can consume. An axis
// becomes its centre point and two points +-50 mm along it; a centre becomes one point. Each
// point is fixed in a segment's local frame and carried into the lab by that segment's pose per
// frame (x_lab = R x_local + t, docs/methods.md §1), so it moves with the segment like a real marker.
#pragma once
#include <Eigen/Core>
#include <string>
#include <vector>

#include <cstdint>

#include "trial/trial.h"

namespace jointfit {

/// A rigid body's pose per frame; frames with valid == 0 have no pose (their points are missing).
struct RigidTrack {
  std::vector<Eigen::Matrix3d> R;
  std::vector<Eigen::Vector3d> t;
  std::vector<unsigned char> valid;
  int frames() const { return static_cast<int>(valid.size()); }
};

/// From 12 numbers per frame (R row-major, then t; NaN = no pose), as the binding hands poses out.
RigidTrack trackFromTransforms(const std::vector<double>& transforms);

/// Poses in another trial of the segment whose local shape is `shapeLocal` (3 x n, columns in
/// the order of `markers`): per frame the least-squares fit (Eigen::umeyama, no scaling) of the
/// shape to its visible markers. A frame needs >= 3 visible markers that are not collinear
/// (second singular value of the centred visible shape >= 1 mm) and an RMS residual below
/// maxResidualMm; otherwise it has no pose. This places a result of a functional trial into,
/// e.g., the static trial of the same subject, in the same segment frame.
RigidTrack fitShapeTrack(const Trial& trial, const std::vector<int>& markers, const Eigen::Matrix3Xd& shapeLocal,
                         double maxResidualMm = 10.0);

/// What to turn into virtual markers: one result in both segments' frames.
struct JointGeometry {
  bool isAxis = true;
  Eigen::Vector3d pointReference = Eigen::Vector3d::Zero();      ///< axis point or centre, reference frame
  Eigen::Vector3d directionReference = Eigen::Vector3d::UnitZ(); ///< axis only (unit)
  Eigen::Vector3d pointMoving = Eigen::Vector3d::Zero();
  Eigen::Vector3d directionMoving = Eigen::Vector3d::UnitZ();
  std::string side;   ///< "left", "right" or "" (unknown)
  std::string joint;  ///< "knee", "hip", "ankle", ... or "" (unknown: the neutral JC1 labels)
};

struct VirtualMarkerOptions {
  double halfLengthMm = 50.0;  ///< the axis points lie this far either side of the centre
  bool movingCopy = false;     ///< also the same points carried by the moving segment
  std::string movingSuffix = "_MOV";
  /// Labels instead of the defaults, in order: axis JC, AX_LAT, AX_MED; centre JC. Empty = default.
  std::vector<std::string> labels;
};

struct VirtualMarker {
  std::string label;
  std::string description;
  Eigen::Vector3d local = Eigen::Vector3d::Zero();
  bool onMoving = false;  ///< carried by the moving segment (else the reference)
};

/// The default labels of one result (lab practice): side letter (R/L, none when unknown) + joint
/// letter (K knee, H hip, A ankle, S shoulder, E elbow, W wrist) + JC / AX_LAT / AX_MED, e.g.
/// RKJC, RKAX_LAT, RKAX_MED, RHJC. A joint of unknown kind gets the neutral JC1 (RJC1, RJC1_AX_LAT,
/// RJC1_AX_MED), so that a pipeline reading KJC or HJC never takes it for a knee or a hip.
std::vector<std::string> defaultVirtualLabels(bool isAxis, const std::string& side, const std::string& joint);

/// The markers of one result, labelled as defaultVirtualLabels (or o.labels).
/// AX_LAT = centre + halfLength x direction for a right joint, centre - halfLength x direction
/// for a left one: the lateral end when the axis points to the subject's right (the knee
/// flexion axis convention of Grood & Suntay / ISB). With no side, AX_LAT is the + end.
/// An empty string in the returned message means success; otherwise no markers are returned.
std::vector<VirtualMarker> virtualMarkers(const JointGeometry& g, const VirtualMarkerOptions& o, std::string& message);

/// Frames x markers.size() trajectories (mm, NaN where the carrying segment has no pose).
/// `moving` may be empty when no marker is onMoving. Both tracks must have the same frames.
Trial carryVirtualMarkers(const std::vector<VirtualMarker>& markers, const RigidTrack& reference,
                          const RigidTrack& moving, double rateHz, int firstFrame);

/// Where a segment is in the trial being written: its per-frame transforms (12 per frame, as
/// trackFromTransforms takes), or, when those are empty, its marker labels and local shape
/// (3 x n) fitted to that trial (fitShapeTrack): the way a functional result goes onto a static trial.
struct SegmentSource {
  std::vector<double> transforms;
  std::vector<std::string> labels;
  Eigen::Matrix3Xd shape;
};

struct VirtualMarkerJoint {
  JointGeometry geometry;
  VirtualMarkerOptions options;
  SegmentSource reference, moving;  ///< moving only used with options.movingCopy
};

struct VirtualExport {
  bool ok = false;
  std::string code, message;
  std::vector<std::uint8_t> bytes;     ///< the written file
  std::vector<std::string> labels;     ///< the virtual markers added, in order
  std::vector<int> missingFrames;      ///< per added marker: frames without a pose (written missing)
  int frames = 0;
};

/// The file `bytes` (any format readAny reads) with the virtual markers of every joint added:
/// "c3d" rewrites the original C3D (appendC3dPoints: everything else unchanged), "trc" and "csv"
/// write the file's markers plus the virtual ones through writeTrc / writeCsv.
VirtualExport exportVirtualMarkers(const std::uint8_t* bytes, std::size_t size, const std::string& fileName,
                                   const std::vector<VirtualMarkerJoint>& joints, const std::string& format);

}  // namespace jointfit
