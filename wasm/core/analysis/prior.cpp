#include "analysis/prior.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <string>
#include <cmath>
#include <limits>

namespace jointfit {

PelvisFrame pelvisFrame(const Eigen::Vector3d& rasi, const Eigen::Vector3d& lasi, const Eigen::Vector3d& rpsi,
                        const Eigen::Vector3d& lpsi) {
  PelvisFrame p;
  if (!rasi.allFinite() || !lasi.allFinite() || !rpsi.allFinite() || !lpsi.allFinite()) return p;
  const Eigen::Vector3d midAsis = 0.5 * (rasi + lasi), midPsis = 0.5 * (rpsi + lpsi);
  const Eigen::Vector3d across = rasi - lasi, forward = midAsis - midPsis;
  p.widthMm = across.norm();
  p.depthMm = forward.norm();
  p.origin = midAsis;
  if (!(p.widthMm > 1e-6) || !(p.depthMm > 1e-6)) return p;
  const Eigen::Vector3d z = across / p.widthMm;
  const Eigen::Vector3d xRaw = forward - forward.dot(z) * z;
  // The PSIS midpoint (nearly) on the ASIS line: no anterior direction.
  if (!(xRaw.norm() > 1e-6 * p.depthMm)) return p;
  const Eigen::Vector3d x = xRaw.normalized();
  const Eigen::Vector3d y = z.cross(x);
  p.R.col(0) = x;
  p.R.col(1) = y;
  p.R.col(2) = z;
  p.ok = true;
  return p;
}

Eigen::Vector3d harringtonHipCentre(const PelvisFrame& pelvis, Side side) {
  if (side == Side::Unknown) return Eigen::Vector3d::Constant(std::numeric_limits<double>::quiet_NaN());
  const double pw = pelvis.widthMm, pd = pelvis.depthMm;
  const double z = 0.33 * pw + 7.3;
  return {-0.24 * pd - 9.9, -0.30 * pw - 10.9, side == Side::Right ? z : -z};
}

PelvisLandmarks findPelvisLandmarks(const Trial& trial) {
  PelvisLandmarks l;
  const int M = std::min(trial.markers, static_cast<int>(trial.labels.size()));
  for (int m = 0; m < M; ++m) {
    const LabelReading r = readLabel(trial.labels[static_cast<std::size_t>(m)]);
    const std::string& s = r.stem;
    const bool asis = s == "ASI" || s == "ASIS", psis = s == "PSI" || s == "PSIS";
    const bool sacrum = s == "SACR" || s == "SAC" || s == "SACRUM";
    if (asis && r.side == Side::Right && l.rasi < 0) l.rasi = m;
    else if (asis && r.side == Side::Left && l.lasi < 0) l.lasi = m;
    else if (psis && r.side == Side::Right && l.rpsi < 0) l.rpsi = m;
    else if (psis && r.side == Side::Left && l.lpsi < 0) l.lpsi = m;
    else if (sacrum && r.side == Side::Unknown && l.sacr < 0) l.sacr = m;
  }
  return l;
}

PelvisFrame pelvisFrameAt(const Trial& trial, const PelvisLandmarks& l, int f) {
  if (!l.ok() || f < 0 || f >= trial.frames) return {};
  if (!trial.visible(f, l.rasi) || !trial.visible(f, l.lasi)) return {};
  const Eigen::Vector3d rasi = trial.at(f, l.rasi), lasi = trial.at(f, l.lasi);
  if (l.bothPsis() && trial.visible(f, l.rpsi) && trial.visible(f, l.lpsi))
    return pelvisFrame(rasi, lasi, trial.at(f, l.rpsi), trial.at(f, l.lpsi));
  if (l.sacr >= 0 && trial.visible(f, l.sacr)) return pelvisFrame(rasi, lasi, trial.at(f, l.sacr), trial.at(f, l.sacr));
  return {};
}

HipCentreCheck checkHipCentres(const Trial& trial, int rightCentre, int leftCentre) {
  HipCentreCheck c;
  if (rightCentre < 0 || leftCentre < 0 || rightCentre >= trial.markers || leftCentre >= trial.markers) {
    c.message = "both hip centres are needed";
    return c;
  }
  const PelvisLandmarks l = findPelvisLandmarks(trial);
  if (!l.ok()) {
    c.message = "no pelvis landmarks (RASI, LASI and RPSI/LPSI or SACR) found by label";
    return c;
  }
  Eigen::Vector3d sr = Eigen::Vector3d::Zero(), sl = Eigen::Vector3d::Zero(), pr = Eigen::Vector3d::Zero(),
                  pl = Eigen::Vector3d::Zero();
  for (int f = 0; f < trial.frames; ++f) {
    if (!trial.visible(f, rightCentre) || !trial.visible(f, leftCentre)) continue;
    const PelvisFrame p = pelvisFrameAt(trial, l, f);
    if (!p.ok) continue;
    sr += p.toLocal(trial.at(f, rightCentre));
    sl += p.toLocal(trial.at(f, leftCentre));
    pr += harringtonHipCentre(p, Side::Right);
    pl += harringtonHipCentre(p, Side::Left);
    ++c.frames;
  }
  if (c.frames == 0) {
    c.message = "the pelvis landmarks and both hip centres are never visible together";
    return c;
  }
  c.right = sr / c.frames;
  c.left = sl / c.frames;
  c.predictedRight = pr / c.frames;
  c.predictedLeft = pl / c.frames;
  const Eigen::Vector3d mirrored(c.left.x(), c.left.y(), -c.left.z());
  c.mirrorMm = (c.right - mirrored).norm();
  c.rightFromPredictionMm = (c.right - c.predictedRight).norm();
  c.leftFromPredictionMm = (c.left - c.predictedLeft).norm();
  c.ok = true;
  return c;
}

}  // namespace jointfit
