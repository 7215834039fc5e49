// Virtual markers of a joint result (see virtual_markers.h).
#include "analysis/virtual_markers.h"

#include <Eigen/Geometry>
#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <utility>
#include <limits>

#include "readers/c3d/append.h"
#include "readers/recording.h"

namespace jointfit {
namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kMinSpreadMm = 1.0;  // second singular value / sqrt(n) of a usable visible shape
}  // namespace

RigidTrack trackFromTransforms(const std::vector<double>& T) {
  RigidTrack track;
  const std::size_t F = T.size() / 12;
  track.R.assign(F, Eigen::Matrix3d::Identity());
  track.t.assign(F, Eigen::Vector3d::Zero());
  track.valid.assign(F, 0);
  for (std::size_t f = 0; f < F; ++f) {
    const double* p = &T[12 * f];
    bool ok = true;
    for (int k = 0; k < 12; ++k) ok = ok && std::isfinite(p[k]);
    if (!ok) continue;
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) track.R[f](r, c) = p[3 * r + c];
    track.t[f] = Eigen::Vector3d(p[9], p[10], p[11]);
    track.valid[f] = 1;
  }
  return track;
}

RigidTrack fitShapeTrack(const Trial& trial, const std::vector<int>& markers, const Eigen::Matrix3Xd& shapeLocal,
                         double maxResidualMm) {
  RigidTrack track;
  const int F = trial.frames;
  track.R.assign(static_cast<std::size_t>(F), Eigen::Matrix3d::Identity());
  track.t.assign(static_cast<std::size_t>(F), Eigen::Vector3d::Zero());
  track.valid.assign(static_cast<std::size_t>(F), 0);
  if (static_cast<Eigen::Index>(markers.size()) != shapeLocal.cols()) return track;
  for (int f = 0; f < F; ++f) {
    std::vector<int> seen;
    for (std::size_t k = 0; k < markers.size(); ++k)
      if (markers[k] >= 0 && markers[k] < trial.markers && trial.visible(f, markers[k])) seen.push_back(static_cast<int>(k));
    if (seen.size() < 3) continue;
    Eigen::Matrix3Xd local(3, seen.size()), lab(3, seen.size());
    for (std::size_t j = 0; j < seen.size(); ++j) {
      local.col(static_cast<Eigen::Index>(j)) = shapeLocal.col(seen[j]);
      lab.col(static_cast<Eigen::Index>(j)) = trial.at(f, markers[static_cast<std::size_t>(seen[j])]);
    }
    const Eigen::Matrix3Xd centred = local.colwise() - local.rowwise().mean();
    Eigen::JacobiSVD<Eigen::Matrix3Xd> svd(centred);
    if (svd.singularValues()(1) / std::sqrt(static_cast<double>(seen.size())) < kMinSpreadMm) continue;
    // Least-squares rigid transform local -> lab (Umeyama 1991, without scaling).
    const Eigen::Matrix4d T = Eigen::umeyama(local, lab, false);
    const Eigen::Matrix3d R = T.topLeftCorner<3, 3>();
    const Eigen::Vector3d t = T.topRightCorner<3, 1>();
    const double rms = std::sqrt(((R * local).colwise() + t - lab).colwise().squaredNorm().mean());
    if (!(rms <= maxResidualMm)) continue;
    track.R[static_cast<std::size_t>(f)] = R;
    track.t[static_cast<std::size_t>(f)] = t;
    track.valid[static_cast<std::size_t>(f)] = 1;
  }
  return track;
}

std::vector<std::string> defaultVirtualLabels(bool isAxis, const std::string& side, const std::string& joint) {
  const std::string sideLetter = side == "right" ? "R" : side == "left" ? "L" : "";
  // A named joint by its letter; an unknown one by a neutral name, never a knee's or a hip's.
  const std::pair<const char*, const char*> letters[] = {{"knee", "K"},     {"hip", "H"},   {"ankle", "A"},
                                                         {"shoulder", "S"}, {"elbow", "E"}, {"wrist", "W"}};
  std::string letter;
  for (const auto& l : letters)
    if (joint == l.first) letter = l.second;
  if (letter.empty())
    return isAxis ? std::vector<std::string>{sideLetter + "JC1", sideLetter + "JC1_AX_LAT", sideLetter + "JC1_AX_MED"}
                  : std::vector<std::string>{sideLetter + "JC1"};
  const std::string stem = sideLetter + letter;
  return isAxis ? std::vector<std::string>{stem + "JC", stem + "AX_LAT", stem + "AX_MED"} : std::vector<std::string>{stem + "JC"};
}

std::vector<VirtualMarker> virtualMarkers(const JointGeometry& g, const VirtualMarkerOptions& o, std::string& message) {
  message.clear();
  std::vector<std::string> names = defaultVirtualLabels(g.isAxis, g.side, g.joint);
  if (!o.labels.empty()) {
    if (o.labels.size() != names.size()) {
      message = g.isAxis ? "an axis needs 3 labels (centre, lateral, medial)" : "a centre needs 1 label";
      return {};
    }
    names = o.labels;
  }
  if (!(o.halfLengthMm > 0) || !std::isfinite(o.halfLengthMm)) {
    message = "the axis half-length must be a positive number of mm";
    return {};
  }
  const std::string jointWord = g.joint.empty() ? (g.isAxis ? "axis of an unnamed joint (name it with --joint or --labels)"
                                                            : "centre of an unnamed joint (name it with --joint or --labels)")
                                                 : g.joint + (g.isAxis ? " axis" : " centre");
  // +direction is lateral on a right joint, medial on a left one (axis pointing to the right).
  const double lateralSign = g.side == "left" ? -1.0 : 1.0;
  std::vector<VirtualMarker> out;
  auto add = [&](bool moving) {
    const Eigen::Vector3d c = moving ? g.pointMoving : g.pointReference;
    const std::string suffix = moving ? o.movingSuffix : "";
    const std::string by = moving ? " (moving segment)" : "";
    out.push_back({names[0] + suffix, "jointfit " + jointWord + (g.isAxis ? " centre point" : "") + by, c, moving});
    if (!g.isAxis) return;
    const Eigen::Vector3d d = (moving ? g.directionMoving : g.directionReference).normalized();
    const std::string mm = std::to_string(static_cast<int>(std::lround(o.halfLengthMm)));
    out.push_back({names[1] + suffix, "jointfit " + jointWord + " lateral end, " + mm + " mm from the centre" + by,
                   c + lateralSign * o.halfLengthMm * d, moving});
    out.push_back({names[2] + suffix, "jointfit " + jointWord + " medial end, " + mm + " mm from the centre" + by,
                   c - lateralSign * o.halfLengthMm * d, moving});
  };
  add(false);
  if (o.movingCopy) add(true);
  for (const auto& m : out)
    if (!m.local.allFinite()) {
      message = "the result has no finite point to place";
      return {};
    }
  return out;
}

Trial carryVirtualMarkers(const std::vector<VirtualMarker>& markers, const RigidTrack& reference,
                          const RigidTrack& moving, double rateHz, int firstFrame) {
  Trial t;
  t.frames = reference.frames();
  t.markers = static_cast<int>(markers.size());
  t.rateHz = rateHz;
  t.firstFrame = firstFrame;
  for (const auto& m : markers) t.labels.push_back(m.label);
  t.xyz.assign(static_cast<std::size_t>(t.frames) * markers.size() * 3, kNaN);
  for (int f = 0; f < t.frames; ++f)
    for (std::size_t k = 0; k < markers.size(); ++k) {
      const RigidTrack& track = markers[k].onMoving ? moving : reference;
      if (f >= track.frames() || !track.valid[static_cast<std::size_t>(f)]) continue;
      const Eigen::Vector3d x = track.R[static_cast<std::size_t>(f)] * markers[k].local + track.t[static_cast<std::size_t>(f)];
      double* p = &t.xyz[(static_cast<std::size_t>(f) * markers.size() + k) * 3];
      p[0] = x[0];
      p[1] = x[1];
      p[2] = x[2];
    }
  return t;
}

namespace {
VirtualExport exportFailure(const std::string& code, const std::string& message) {
  VirtualExport e;
  e.code = code;
  e.message = message;
  return e;
}
}  // namespace

VirtualExport exportVirtualMarkers(const std::uint8_t* bytes, std::size_t size, const std::string& fileName,
                                   const std::vector<VirtualMarkerJoint>& joints, const std::string& format) {
  if (format != "c3d" && format != "trc" && format != "csv") return exportFailure("invalid-input", "format must be c3d, trc or csv");
  if (joints.empty()) return exportFailure("invalid-input", "no joint to write as virtual markers");
  const ReadOutcome read = readAny(bytes, size, fileName);
  if (!read.ok) return exportFailure(read.error.code, read.error.message);
  if (format == "c3d" && read.recording.format != "c3d")
    return exportFailure("invalid-input", fileName + " is " + read.recording.format + ", not C3D: write it as TRC or CSV");
  const Trial& trial = read.recording.trial;
  auto track = [&](const SegmentSource& s, const char* role, RigidTrack& out) -> std::string {
    if (!s.transforms.empty()) {
      if (s.transforms.size() != static_cast<std::size_t>(trial.frames) * 12)
        return std::string("the ") + role + " poses have " + std::to_string(s.transforms.size() / 12) + " frames but " +
               fileName + " has " + std::to_string(trial.frames);
      out = trackFromTransforms(s.transforms);
      return "";
    }
    if (s.labels.size() < 3 || static_cast<Eigen::Index>(s.labels.size()) != s.shape.cols())
      return std::string("the ") + role + " segment needs its poses, or >= 3 marker labels with their local shape";
    std::vector<int> idx;
    for (const auto& l : s.labels) {
      const int m = trial.find(l);
      if (m < 0) return std::string("the ") + role + " segment's marker " + l + " is not in " + fileName;
      idx.push_back(m);
    }
    out = fitShapeTrack(trial, idx, s.shape);
    return "";
  };
  Trial added;
  added.frames = trial.frames;
  std::vector<std::string> descriptions;
  VirtualExport out;
  for (const auto& j : joints) {
    std::string msg;
    const std::vector<VirtualMarker> markers = virtualMarkers(j.geometry, j.options, msg);
    if (!msg.empty()) return exportFailure("invalid-input", msg);
    RigidTrack ref, mov;
    if (!(msg = track(j.reference, "reference", ref)).empty()) return exportFailure("invalid-input", msg);
    if (j.options.movingCopy && !(msg = track(j.moving, "moving", mov)).empty()) return exportFailure("invalid-input", msg);
    const Trial v = carryVirtualMarkers(markers, ref, mov, trial.rateHz, trial.firstFrame);
    // append v's columns to `added`
    std::vector<double> xyz(static_cast<std::size_t>(trial.frames) * static_cast<std::size_t>(added.markers + v.markers) * 3);
    for (int f = 0; f < trial.frames; ++f) {
      std::copy_n(added.xyz.data() + static_cast<std::size_t>(f) * added.markers * 3, static_cast<std::size_t>(added.markers) * 3,
                  xyz.data() + static_cast<std::size_t>(f) * (added.markers + v.markers) * 3);
      std::copy_n(v.xyz.data() + static_cast<std::size_t>(f) * v.markers * 3, static_cast<std::size_t>(v.markers) * 3,
                  xyz.data() + (static_cast<std::size_t>(f) * (added.markers + v.markers) + added.markers) * 3);
    }
    added.xyz = std::move(xyz);
    added.markers += v.markers;
    for (const auto& m : markers) {
      added.labels.push_back(m.label);
      descriptions.push_back(m.description);
      int missing = 0;
      const RigidTrack& t = m.onMoving ? mov : ref;
      for (int f = 0; f < trial.frames; ++f) missing += !(f < t.frames() && t.valid[static_cast<std::size_t>(f)]);
      out.missingFrames.push_back(missing);
    }
  }
  out.labels = added.labels;
  out.frames = trial.frames;
  if (format == "c3d") {
    AddedPoints a{trial.frames, added.labels, descriptions, added.xyz};
    C3dAppendOutcome w = appendC3dPoints(bytes, size, a);
    if (!w.ok) return exportFailure(w.code, w.message);
    out.bytes = std::move(w.bytes);
  } else {
    for (const auto& l : added.labels)
      if (trial.find(l) >= 0) return exportFailure("invalid-input", "the file already has a marker labelled " + l);
    Trial all = trial;
    all.markers = trial.markers + added.markers;
    all.labels.insert(all.labels.end(), added.labels.begin(), added.labels.end());
    all.xyz.assign(static_cast<std::size_t>(trial.frames) * all.markers * 3, 0.0);
    for (int f = 0; f < trial.frames; ++f) {
      std::copy_n(trial.xyz.data() + static_cast<std::size_t>(f) * trial.markers * 3, static_cast<std::size_t>(trial.markers) * 3,
                  all.xyz.data() + static_cast<std::size_t>(f) * all.markers * 3);
      std::copy_n(added.xyz.data() + static_cast<std::size_t>(f) * added.markers * 3, static_cast<std::size_t>(added.markers) * 3,
                  all.xyz.data() + (static_cast<std::size_t>(f) * all.markers + trial.markers) * 3);
    }
    const std::string text = format == "trc" ? writeTrc(all) : writeCsv(all);
    out.bytes.assign(text.begin(), text.end());
  }
  out.ok = true;
  return out;
}

}  // namespace jointfit
