#include "analysis/analysis.h"

#include <algorithm>

#include "analysis/accuracy.h"

namespace jointfit {

Analysis analyse(const Trial& trial, const AnalysisRequest& q) {
  Analysis a;
  auto fail = [&](Status s, std::string msg) {
    a.status = s;
    a.message = std::move(msg);
    return std::move(a);
  };
  if (trial.frames <= 0 || trial.markers <= 0) return fail(Status::InvalidInput, "the trial has no frames or no markers");
  const int first = q.first < 0 ? 0 : q.first;
  const int last = q.last < 0 ? trial.frames - 1 : q.last;
  for (int r : q.reference)
    if (std::find(q.moving.begin(), q.moving.end(), r) != q.moving.end() && r >= 0 && r < trial.markers)
      return fail(Status::InvalidInput, "marker " + trial.labels[r] + " is in both segments");
  a.reference = estimatePoses(trial, q.reference, first, last, q.pose);
  if (a.reference.status != Status::Ok) return fail(a.reference.status, "reference segment: " + a.reference.message);
  a.moving = estimatePoses(trial, q.moving, first, last, q.pose);
  if (a.moving.status != Status::Ok) return fail(a.moving.status, "moving segment: " + a.moving.message);
  const bool withMarkers = std::any_of(q.methods.begin(), q.methods.end(), needsMarkers);
  a.data = makeJointData(trial, a.reference, a.moving, withMarkers);
  if (a.data.size() == 0)
    return fail(Status::TooFewFrames, "no frame has a pose of both segments (check gaps and the frame range)");
  a.motion = motionRange(a.data);
  if (q.atFrame < 0) {
    a.atIndex = 0;
  } else {
    const auto it = std::lower_bound(a.data.frames.begin(), a.data.frames.end(), q.atFrame);
    if (it == a.data.frames.end() || *it != q.atFrame)
      return fail(Status::InvalidInput, "frame index " + std::to_string(q.atFrame) +
                                            " has no pose of both segments, so no lab result can be given there");
    a.atIndex = static_cast<int>(it - a.data.frames.begin());
  }
  a.atFrame = a.data.frames[a.atIndex];
  const int i = a.atIndex;
  const Eigen::Vector3d midpoint = 0.5 * (a.data.t[i] + a.data.d[i]);
  for (Method m : q.methods) {
    MethodOutput out;
    out.result = estimate(m, a.data, q.estimate);
    if (q.estimate.accuracy > 0 && out.result.ok())
      out.result.accuracy = simulatedAccuracy(trial, a.reference, a.moving, a.data, m, out.result, q.estimate, q.pose);
    if (out.result.ok()) {
      if (out.result.isAxis) out.labAxis = labAxisAt(out.result, a.data, i, midpoint);
      else out.labCentre = labCentreAt(out.result, a.data, i);
    }
    a.outputs.push_back(std::move(out));
  }
  return a;
}

}  // namespace jointfit
