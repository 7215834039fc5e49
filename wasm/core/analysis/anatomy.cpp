#include "analysis/anatomy.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <utility>

#include "analysis/analysis.h"
#include "analysis/segments.h"
#include "estimators/geometry.h"

namespace jointfit {

namespace {

std::string upper(const std::string& s) {
  std::string u = s;
  for (char& c : u) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  return u;
}

bool startsWith(const std::string& s, const char* p) { return s.rfind(p, 0) == 0; }

// Two-letter segment codes followed by a number (Eb015's PV1 LTH1 LSK1 RFT1, the sample files'
// RTA1 RAR1 RFA1): TH thigh, SK/SH shank, FT foot, PV/PL pelvis, TA/TR trunk, HD head, AR/UA
// upper arm, FA forearm, HA/HN hand.
BodyPart partOfCode(const std::string& stem) {
  if (stem.size() < 3 || !std::isdigit(static_cast<unsigned char>(stem[2]))) return BodyPart::Other;
  const std::string code = stem.substr(0, 2);
  static const std::pair<const char*, BodyPart> codes[] = {
      {"TH", BodyPart::Thigh},  {"SK", BodyPart::Shank},    {"SH", BodyPart::Shank},   {"FT", BodyPart::Foot},
      {"PV", BodyPart::Pelvis}, {"PL", BodyPart::Pelvis},   {"TA", BodyPart::Trunk},   {"TR", BodyPart::Trunk},
      {"HD", BodyPart::Head},   {"AR", BodyPart::UpperArm}, {"UA", BodyPart::UpperArm}, {"FA", BodyPart::Forearm},
      {"HA", BodyPart::Hand},   {"HN", BodyPart::Hand}};
  for (const auto& c : codes)
    if (code == c.first) return c.second;
  return BodyPart::Other;
}

BodyPart partOfStem(const std::string& stem) {
  const BodyPart coded = partOfCode(stem);
  if (coded != BodyPart::Other) return coded;
  static const char* pelvis[] = {"ASI", "PSI", "SACR", "SAC", "VSAC", "PELV", "ILC", "S1", "S2", "S3"};
  // Epicondyles belong to the femur; "KNE" also covers KNEE, KNEM, KNEEOUT.
  static const char* thigh[] = {"THI", "FEM", "GT", "TRO", "KNE", "LFE", "MFE", "FE", "LEPI", "MEPI",
                                "LFC", "MFC", "FLE", "FME"};
  static const char* shank[] = {"TIB", "SHK", "SHA", "SHIN", "LEG", "ATT", "TT", "ANK", "LM", "MM", "SPH"};
  static const char* foot[] = {"TOE", "HEE", "HEEL", "MT", "NAV", "CAL", "FOOT"};
  static const char* trunk[] = {"C7", "T8", "T10", "T12", "CLAV", "STR", "STERN", "XIP", "SUP", "BAK", "SHO", "ACR"};
  static const char* head[] = {"HD", "FHD", "BHD", "HEAD"};
  static const char* upperArm[] = {"UPA", "HUM", "UARM", "ELB"};
  static const char* forearm[] = {"FRA", "FRM", "FARM", "FORE", "WRA", "WRB", "WRI", "WRS", "RAD", "ULN"};
  static const char* hand[] = {"FIN", "HAND", "MCP"};
  for (const char* p : pelvis) if (startsWith(stem, p)) return BodyPart::Pelvis;
  for (const char* p : thigh) if (startsWith(stem, p)) return BodyPart::Thigh;
  for (const char* p : shank) if (startsWith(stem, p)) return BodyPart::Shank;
  for (const char* p : foot) if (startsWith(stem, p)) return BodyPart::Foot;
  for (const char* p : trunk) if (startsWith(stem, p)) return BodyPart::Trunk;
  for (const char* p : head) if (startsWith(stem, p)) return BodyPart::Head;
  for (const char* p : upperArm) if (startsWith(stem, p)) return BodyPart::UpperArm;
  for (const char* p : forearm) if (startsWith(stem, p)) return BodyPart::Forearm;
  for (const char* p : hand) if (startsWith(stem, p)) return BodyPart::Hand;
  return BodyPart::Other;
}

// A lateral/medial pair of stems, e.g. KNE (lateral, Plug-in Gait) and KNEM (medial).
struct LandmarkPair {
  const char* lateral;
  const char* medial;
};
constexpr LandmarkPair kLandmarkPairs[] = {{"LFE", "MFE"},     {"KNE", "KNEM"},  {"LEPI", "MEPI"},
                                           {"FLE", "FME"},     {"LFC", "MFC"},   {"KNEEOUT", "KNEEIN"},
                                           {"KNEL", "KNEM"},   {"LKNE", "MKNE"}, {"LKNEE", "MKNEE"}};

// Mean over the analysed frames of a lab point (given per trial frame, may be absent) carried into
// the reference frame: R_i^T (x_i - t_i).
template <class PointAt>
bool meanInReference(const JointData& d, PointAt pointAt, Eigen::Vector3d& out) {
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  int n = 0;
  for (int i = 0; i < d.size(); ++i) {
    Eigen::Vector3d x;
    if (!pointAt(d.frames[static_cast<std::size_t>(i)], x)) continue;
    sum += d.R[static_cast<std::size_t>(i)].transpose() * (x - d.t[static_cast<std::size_t>(i)]);
    ++n;
  }
  if (n == 0) return false;
  out = sum / n;
  return true;
}

// The same, for a lab vector (no translation).
template <class VectorAt>
bool meanVectorInReference(const JointData& d, VectorAt vectorAt, Eigen::Vector3d& out) {
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  int n = 0;
  for (int i = 0; i < d.size(); ++i) {
    Eigen::Vector3d v;
    if (!vectorAt(d.frames[static_cast<std::size_t>(i)], v)) continue;
    sum += d.R[static_cast<std::size_t>(i)].transpose() * v;
    ++n;
  }
  if (n == 0) return false;
  out = sum / n;
  return true;
}

}  // namespace

const char* sideName(Side s) { return s == Side::Left ? "left" : s == Side::Right ? "right" : ""; }
const char* jointName(JointName j) {
  switch (j) {
    case JointName::Knee: return "knee";
    case JointName::Hip: return "hip";
    case JointName::Ankle: return "ankle";
    case JointName::Shoulder: return "shoulder";
    case JointName::Elbow: return "elbow";
    case JointName::Wrist: return "wrist";
    default: return "";
  }
}
const char* bodyPartName(BodyPart p) {
  switch (p) {
    case BodyPart::Pelvis: return "pelvis";
    case BodyPart::Thigh: return "thigh";
    case BodyPart::Shank: return "shank";
    case BodyPart::Foot: return "foot";
    case BodyPart::Trunk: return "trunk";
    case BodyPart::Head: return "head";
    case BodyPart::UpperArm: return "upper-arm";
    case BodyPart::Forearm: return "forearm";
    case BodyPart::Hand: return "hand";
    default: return "other";
  }
}
JointName adjacentJoint(BodyPart a, BodyPart b, bool& aProximal) {
  struct Adjacent { BodyPart proximal, distal; JointName joint; };
  static const Adjacent kAdjacent[] = {
      {BodyPart::Pelvis, BodyPart::Thigh, JointName::Hip},      {BodyPart::Thigh, BodyPart::Shank, JointName::Knee},
      {BodyPart::Shank, BodyPart::Foot, JointName::Ankle},      {BodyPart::Trunk, BodyPart::UpperArm, JointName::Shoulder},
      {BodyPart::UpperArm, BodyPart::Forearm, JointName::Elbow}, {BodyPart::Forearm, BodyPart::Hand, JointName::Wrist}};
  for (const Adjacent& j : kAdjacent) {
    if (a == j.proximal && b == j.distal) { aProximal = true; return j.joint; }
    if (b == j.proximal && a == j.distal) { aProximal = false; return j.joint; }
  }
  return JointName::Unknown;
}
bool isLandmarkStem(const std::string& stem) {
  static const char* landmarks[] = {"KNE", "LFE", "MFE", "LEPI", "MEPI", "LFC", "MFC", "FLE", "FME", "ELB"};
  for (const char* p : landmarks)
    if (startsWith(stem, p)) return true;
  return stem == "FE";
}
bool sideFromName(const std::string& name, Side& s) {
  if (name == "left") { s = Side::Left; return true; }
  if (name == "right") { s = Side::Right; return true; }
  return false;
}
bool jointFromName(const std::string& name, JointName& j) {
  if (name == "knee") { j = JointName::Knee; return true; }
  for (JointName k : {JointName::Knee, JointName::Hip, JointName::Ankle, JointName::Shoulder, JointName::Elbow,
                      JointName::Wrist})
    if (name == jointName(k)) { j = k; return true; }
  return false;
}

LabelReading readLabel(const std::string& label) {
  LabelReading r;
  const std::size_t colon = label.find(':');
  std::string u = upper(colon != std::string::npos && colon > 0 && colon + 1 < label.size() ? label.substr(colon + 1) : label);
  auto strip = [&](std::size_t n, Side s) {
    r.side = s;
    u = u.substr(n);
    if (!u.empty() && (u[0] == '_' || u[0] == '.' || u[0] == ' ')) u = u.substr(1);
  };
  if (startsWith(u, "LEFT")) strip(4, Side::Left);
  else if (startsWith(u, "RIGHT")) strip(5, Side::Right);
  else if (u.size() >= 3 && (u[0] == 'L' || u[0] == 'R')) {
    // "L"/"R" is a side when the rest names a body part ("RTHI1", "RLFE", "LASI") or when the
    // whole label names none ("RSHO"): "LEG1" is the stem LEG without a side ("EG1" names
    // nothing), "LFE" reads as a left FE.
    const std::string rest = u.substr((u[1] == '_' || u[1] == '.') ? 2 : 1);
    if (partOfStem(rest) != BodyPart::Other || partOfStem(u) == BodyPart::Other)
      strip(1, u[0] == 'L' ? Side::Left : Side::Right);
  }
  r.stem = u;
  r.part = partOfStem(u);
  return r;
}

Side sideFromFileName(const std::string& fileName) {
  std::string u = upper(fileName);
  const std::size_t slash = u.find_last_of("/\\");
  if (slash != std::string::npos) u = u.substr(slash + 1);
  if (u.find("RIGHT") != std::string::npos && u.find("LEFT") == std::string::npos) return Side::Right;
  if (u.find("LEFT") != std::string::npos && u.find("RIGHT") == std::string::npos) return Side::Left;
  // An L/R letter right before "KNEE", "KNE" or "HIP", not itself after a letter ("func_rknee").
  for (const char* j : {"KNE", "HIP"}) {
    for (std::size_t p = u.find(j); p != std::string::npos; p = u.find(j, p + 1)) {
      if (p == 0) continue;
      const char c = u[p - 1];
      if ((c == 'L' || c == 'R') && (p < 2 || !std::isalpha(static_cast<unsigned char>(u[p - 2]))))
        return c == 'L' ? Side::Left : Side::Right;
    }
  }
  return Side::Unknown;
}

JointName jointFromFileName(const std::string& fileName) {
  const std::string u = upper(fileName);
  // "KNE" and "HIP" as before; the other joints by their whole word. One joint named, or none.
  const std::pair<const char*, JointName> words[] = {{"KNE", JointName::Knee},        {"HIP", JointName::Hip},
                                                     {"ANKLE", JointName::Ankle},     {"SHOULDER", JointName::Shoulder},
                                                     {"ELBOW", JointName::Elbow},     {"WRIST", JointName::Wrist}};
  JointName found = JointName::Unknown;
  for (const auto& w : words)
    if (u.find(w.first) != std::string::npos) {
      if (found != JointName::Unknown) return JointName::Unknown;
      found = w.second;
    }
  return found;
}

Side sideOfMarkers(const Trial& trial, const std::vector<int>& markers) {
  int l = 0, r = 0;
  for (int m : markers) {
    if (m < 0 || static_cast<std::size_t>(m) >= trial.labels.size()) continue;
    const Side s = readLabel(trial.labels[static_cast<std::size_t>(m)]).side;
    l += s == Side::Left;
    r += s == Side::Right;
  }
  return l > r ? Side::Left : r > l ? Side::Right : Side::Unknown;
}

BodyPart partOfMarkers(const Trial& trial, const std::vector<int>& markers) {
  int count[kBodyPartCount] = {};
  for (int m : markers)
    if (m >= 0 && static_cast<std::size_t>(m) < trial.labels.size())
      ++count[static_cast<int>(readLabel(trial.labels[static_cast<std::size_t>(m)]).part)];
  int best = 0;
  for (int k = 1; k < kBodyPartCount; ++k)
    if (count[k] > count[best] || (best == 0 && count[k] > 0 && 2 * count[k] >= count[0])) best = k;
  // A named part wins when at least a third of the markers name it.
  if (best != 0 && 3 * count[best] < static_cast<int>(markers.size())) best = 0;
  return static_cast<BodyPart>(best);
}

std::vector<int> proposeLandmarks(const Trial& trial, Side side) {
  const int M = std::min(trial.markers, static_cast<int>(trial.labels.size()));
  std::vector<std::string> whole(static_cast<std::size_t>(M));  // upper case, without the subject
  for (int m = 0; m < M; ++m) {
    const std::string& label = trial.labels[static_cast<std::size_t>(m)];
    const std::size_t colon = label.find(':');
    whole[static_cast<std::size_t>(m)] =
        upper(colon != std::string::npos && colon > 0 && colon + 1 < label.size() ? label.substr(colon + 1) : label);
  }
  const char* prefixes[] = {"", "_", "."};
  const std::string sideWord = side == Side::Left ? "LEFT" : "RIGHT";
  const std::string sideLetter = side == Side::Left ? "L" : "R";
  auto find = [&](const std::string& name) {
    for (int m = 0; m < M; ++m)
      if (whole[static_cast<std::size_t>(m)] == name) return m;
    return -1;
  };
  auto findSided = [&](const char* stem) {
    if (side == Side::Unknown) return -1;
    for (const std::string& s : {sideLetter, sideWord})
      for (const char* sep : prefixes) {
        const int m = find(s + sep + stem);
        if (m >= 0) return m;
      }
    return -1;
  };
  // Sided names first (RLFE/RMFE), then bare ones (LFE/MFE) when the side is known otherwise.
  for (const LandmarkPair& p : kLandmarkPairs) {
    const int lat = findSided(p.lateral), med = findSided(p.medial);
    if (lat >= 0 && med >= 0) return {lat, med};
  }
  if (side != Side::Unknown)
    for (const LandmarkPair& p : kLandmarkPairs) {
      const int lat = find(p.lateral), med = find(p.medial);
      if (lat >= 0 && med >= 0) return {lat, med};
    }
  return {};
}

JointName namedJoint(const Trial& trial, const std::vector<int>& reference, const std::vector<int>& moving,
                     const AnatomyRequest& q, std::string* source) {
  std::string src;
  JointName j = JointName::Unknown;
  if (q.joint != JointName::Unknown) { j = q.joint; src = "user"; }
  else {
    const BodyPart pr = partOfMarkers(trial, reference), pm = partOfMarkers(trial, moving);
    bool refProximal = false;
    if ((j = adjacentJoint(pr, pm, refProximal)) != JointName::Unknown) {
      src = "labels";
    } else if ((j = jointFromFileName(q.fileName)) != JointName::Unknown) {
      src = "file-name";
    }
  }
  if (source) *source = src;
  return j;
}

Side namedSide(const Trial& trial, const std::vector<int>& reference, const std::vector<int>& moving,
               const AnatomyRequest& q, std::string* source) {
  std::string src;
  Side s = q.side;
  if (s != Side::Unknown) src = "user";
  else {
    s = sideOfMarkers(trial, moving);
    if (s == Side::Unknown) s = sideOfMarkers(trial, reference);
    if (s != Side::Unknown) src = "labels";
    else if ((s = sideFromFileName(q.fileName)) != Side::Unknown) src = "file-name";
  }
  if (source) *source = src;
  return s;
}

AnatomyApplied applyAnatomy(const Trial& trial, const std::vector<int>& reference, const std::vector<int>& moving,
                            const AnatomyRequest& q, Analysis& a) {
  AnatomyApplied ap;
  // ---- side and joint ----
  ap.side = namedSide(trial, reference, moving, q, &ap.sideSource);
  ap.joint = namedJoint(trial, reference, moving, q, &ap.jointSource);
  // ---- landmarks: given, else a proposed lateral/medial pair (knee only) ----
  std::vector<int> landmarks = q.landmarks;
  bool lateralMedial = false;  // landmarks[0] lateral, landmarks[1] medial
  if (landmarks.empty() && q.proposeLandmarks && ap.joint != JointName::Hip && ap.side != Side::Unknown) {
    landmarks = proposeLandmarks(trial, ap.side);
    lateralMedial = landmarks.size() == 2;
  } else if (landmarks.size() == 2 && ap.side != Side::Unknown) {
    const std::vector<int> proposed = proposeLandmarks(trial, ap.side);
    lateralMedial = proposed.size() == 2 && proposed[0] == landmarks[0] && proposed[1] == landmarks[1];
    if (proposed.size() == 2 && proposed[0] == landmarks[1] && proposed[1] == landmarks[0]) {
      lateralMedial = true;
      std::swap(landmarks[0], landmarks[1]);
    }
  }
  const JointData& d = a.data;
  auto visibleAt = [&](int f, int m) { return m >= 0 && m < trial.markers && trial.visible(f, m); };

  // ---- the subject's right in the reference frame ----
  Eigen::Vector3d right = Eigen::Vector3d::Zero();
  bool haveRight = false;
  if (lateralMedial) {
    Eigen::Vector3d lateral;
    if (meanVectorInReference(d, [&](int f, Eigen::Vector3d& v) {
          if (!visibleAt(f, landmarks[0]) || !visibleAt(f, landmarks[1])) return false;
          v = trial.at(f, landmarks[0]) - trial.at(f, landmarks[1]);
          return true;
        }, lateral) && lateral.norm() > 1e-9) {
      right = ap.side == Side::Right ? lateral : Eigen::Vector3d(-lateral);
      haveRight = true;
      ap.subjectRightFrom = "epicondyles";
    }
  }
  if (!haveRight) {
    // Bilateral pairs: same stem on both sides.
    std::vector<std::pair<int, int>> pairs;  // (right, left)
    const int M = std::min(trial.markers, static_cast<int>(trial.labels.size()));
    std::vector<LabelReading> rd(static_cast<std::size_t>(M));
    for (int m = 0; m < M; ++m) rd[static_cast<std::size_t>(m)] = readLabel(trial.labels[static_cast<std::size_t>(m)]);
    for (int r = 0; r < M; ++r) {
      if (rd[static_cast<std::size_t>(r)].side != Side::Right || rd[static_cast<std::size_t>(r)].stem.empty()) continue;
      for (int l = 0; l < M; ++l)
        if (rd[static_cast<std::size_t>(l)].side == Side::Left && rd[static_cast<std::size_t>(l)].stem == rd[static_cast<std::size_t>(r)].stem &&
            labelSubject(trial.labels[static_cast<std::size_t>(l)]) == labelSubject(trial.labels[static_cast<std::size_t>(r)])) {
          pairs.emplace_back(r, l);
          break;
        }
    }
    Eigen::Vector3d v;
    if (!pairs.empty() && meanVectorInReference(d, [&](int f, Eigen::Vector3d& out) {
          Eigen::Vector3d s = Eigen::Vector3d::Zero();
          int n = 0;
          for (const auto& p : pairs)
            if (visibleAt(f, p.first) && visibleAt(f, p.second)) {
              s += (trial.at(f, p.first) - trial.at(f, p.second)).normalized();
              ++n;
            }
          if (n == 0) return false;
          out = s / n;
          return true;
        }, v) && v.norm() > 1e-9) {
      right = v;
      haveRight = true;
      ap.subjectRightFrom = "bilateral-markers";
    }
    if (!haveRight && ap.side != Side::Unknown) {
      std::vector<int> midline;
      for (int m = 0; m < M; ++m)
        if (rd[static_cast<std::size_t>(m)].side == Side::Unknown &&
            std::find(reference.begin(), reference.end(), m) == reference.end() &&
            std::find(moving.begin(), moving.end(), m) == moving.end())
          midline.push_back(m);
      Eigen::Vector3d c;
      if (!midline.empty() && meanInReference(d, [&](int f, Eigen::Vector3d& out) {
            Eigen::Vector3d s = Eigen::Vector3d::Zero();
            int n = 0;
            for (int m : midline)
              if (visibleAt(f, m)) { s += trial.at(f, m); ++n; }
            if (n == 0) return false;
            out = s / n;
            return true;
          }, c)) {
        const Eigen::Vector3d lateral = d.jointRef - c;
        if (lateral.norm() > 1e-9) {
          right = ap.side == Side::Right ? lateral : Eigen::Vector3d(-lateral);
          haveRight = true;
          ap.subjectRightFrom = "midline";
        }
      }
    }
  }
  if (haveRight) right.normalize();

  // ---- landmark midpoint in both frames ----
  Eigen::Vector3d lmRef = Eigen::Vector3d::Zero(), lmMov = Eigen::Vector3d::Zero();
  bool haveLandmarks = !landmarks.empty() && landmarks.size() <= 2;
  if (haveLandmarks) {
    auto midAt = [&](int f, Eigen::Vector3d& out) {
      Eigen::Vector3d s = Eigen::Vector3d::Zero();
      for (int m : landmarks) {
        if (!visibleAt(f, m)) return false;
        s += trial.at(f, m);
      }
      out = s / static_cast<double>(landmarks.size());
      return true;
    };
    haveLandmarks = meanInReference(d, midAt, lmRef);
    if (haveLandmarks) {
      // In the moving frame: S_i^T (x_i - d_i).
      Eigen::Vector3d sum = Eigen::Vector3d::Zero();
      int n = 0;
      for (int i = 0; i < d.size(); ++i) {
        Eigen::Vector3d x;
        if (!midAt(d.frames[static_cast<std::size_t>(i)], x)) continue;
        sum += d.S[static_cast<std::size_t>(i)].transpose() * (x - d.d[static_cast<std::size_t>(i)]);
        ++n;
      }
      lmMov = sum / n;
    }
  }

  // ---- every axis output ----
  bool anyAxis = false, signed_ = false;
  std::string why;
  for (MethodOutput& o : a.outputs) {
    Result& r = o.result;
    if (!r.ok() || !r.isAxis) continue;
    anyAxis = true;
    if (haveRight) {
      const double c = r.axisRef.direction.normalized().dot(right);
      if (std::abs(c) >= kMinLateralCosine) {
        signed_ = true;
        if (c < 0) {
          r.axisRef.direction = -r.axisRef.direction;
          r.axisMov.direction = -r.axisMov.direction;
        }
      } else {
        why = "the axis is within 10 deg of perpendicular to the subject's mediolateral direction";
      }
    }
    if (haveLandmarks) {
      r.axisRef.point = nearestOnLine(r.axisRef.point, r.axisRef.direction, lmRef);
      r.axisMov.point = nearestOnLine(r.axisMov.point, r.axisMov.direction, lmMov);
    }
    // Place it in the lab again (the direction may have flipped; the point is the landmark's).
    const int i = a.atIndex;
    if (i >= 0 && i < d.size()) {
      if (haveLandmarks) {
        o.labAxis.direction = d.R[static_cast<std::size_t>(i)] * r.axisRef.direction;
        o.labAxis.point = d.R[static_cast<std::size_t>(i)] * r.axisRef.point + d.t[static_cast<std::size_t>(i)];
      } else {
        o.labAxis = labAxisAt(r, d, i, 0.5 * (d.t[static_cast<std::size_t>(i)] + d.d[static_cast<std::size_t>(i)]));
      }
    }
  }
  if (haveLandmarks && anyAxis) ap.centreLandmarks = landmarks;
  if (!haveLandmarks && !q.landmarks.empty() && anyAxis)
    for (MethodOutput& o : a.outputs)
      if (o.result.ok() && o.result.isAxis)
        o.result.warnings.push_back("the landmarks are never visible together in the analysed frames: the axis point is "
                                    "the one nearest the midpoint of the two segments");
  if (anyAxis) {
    ap.directionConvention = signed_ ? "subject-right" : "largest-component";
    if (!signed_)
      ap.note = !why.empty() ? why
                : ap.side == Side::Unknown ? "no side known (labels, file name or --side) and no bilateral markers"
                                           : "no epicondyles, bilateral markers or midline markers give the subject's right";
  }
  if (!signed_) ap.subjectRightFrom.clear();
  return ap;
}

}  // namespace jointfit
