// OpenSim / Motion Analysis TRC: the header; the rows go through the row engine.
#include <algorithm>
#include <cmath>
#include <string>
#include <string_view>
#include <vector>

#include "readers/text/row_engine.h"

namespace jointfit {
namespace text_detail {
namespace {

using namespace readers_detail;

class TrcReader : public RowEngine {
 public:
  using RowEngine::RowEngine;
  ReadOutcome read(Lines& lines, const Line& firstLine);
};

}  // namespace

// ---- TRC -----------------------------------------------------------------------------------------
ReadOutcome TrcReader::read(Lines& lines, const Line& firstLine) {
  ReadOutcome err;
  const char delim = firstLine.text.find('\t') != std::string_view::npos ? '\t' : ',';
  Line keysLine, valuesLine, namesLine, axisLine;
  if (!lines.next(keysLine) || !lines.next(valuesLine))
    return fail("truncated", "TRC header ends before its DataRate/CameraRate/... value row (line 3)", n_);
  if (!split(keysLine, delim, err)) return err;
  std::vector<std::string_view> keys = cells_;
  if (!split(valuesLine, delim, err)) return err;
  std::vector<std::string_view> values = cells_;
  double dataRate = 0, cameraRate = 0, numFrames = 0, numMarkers = 0, origStart = 0;
  std::string units;
  for (std::size_t c = 0; c < keys.size() && c < values.size(); ++c) {
    double v = 0;
    bool num = isNumber(values[c], v);
    if (iequals(keys[c], "DataRate") && num) dataRate = v;
    if (iequals(keys[c], "CameraRate") && num) cameraRate = v;
    if (iequals(keys[c], "NumFrames") && num) numFrames = v;
    if (iequals(keys[c], "NumMarkers") && num) numMarkers = v;
    if (iequals(keys[c], "OrigDataStartFrame") && num) origStart = v;
    if (iequals(keys[c], "Units")) units = std::string(values[c]);
  }
  (void)origStart;
  if (keys.empty() || !iequals(keys[0], "DataRate"))
    return fail("bad-header", format("TRC line %zu should start with DataRate, found %s", keysLine.number,
                                     excerpt(keysLine.text).c_str()),
                keysLine.offset);
  if (!lines.next(namesLine)) return fail("truncated", "TRC header ends before the Frame#/Time/names row (line 4)", n_);
  if (!split(namesLine, delim, err)) return err;
  std::vector<std::string> names;
  Layout layout;
  for (std::size_t c = 0; c < cells_.size(); ++c) {
    std::string_view h = cells_[c];
    if (c == 0 && istartsWith(h, "Frame")) {
      layout.setSpecial(0, Layout::kFrame);
    } else if (c == 1 && iequals(h, "Time")) {
      layout.setSpecial(1, Layout::kTime);
    } else if (c >= 2 && !h.empty()) {
      names.push_back(labelText(h));
    }
  }
  if (layout.target.empty()) layout.setSpecial(0, Layout::kFrame);
  if (layout.target.size() < 2) layout.setSpecial(1, Layout::kTime);
  // X1 Y1 Z1 row: column of each marker's coordinates
  Line pending;
  bool hasPending = false;
  std::vector<std::size_t> xCol;
  if (lines.next(axisLine)) {
    if (!split(axisLine, delim, err)) return err;
    double v;
    std::size_t fne = 0;
    while (fne < cells_.size() && cells_[fne].empty()) ++fne;
    if (fne < cells_.size() && isNumber(cells_[fne], v) && fne == 0) {
      pending = axisLine;  // no axis row
      hasPending = true;
    } else {
      for (std::size_t c = 2; c < cells_.size(); ++c)
        if (isAxis(cells_[c], 'X')) xCol.push_back(c);
    }
  }
  std::size_t count = xCol.empty() ? names.size() : xCol.size();
  for (std::size_t m = 0; m < count; ++m) {
    std::size_t c = xCol.empty() ? 2 + 3 * m : xCol[m];
    layout.setMarker(c, m < names.size() ? names[m] : std::string());
  }
  if (names.size() != count)
    notes_.push_back(format("the TRC names row has %zu names for %zu markers", names.size(), count));
  if (numMarkers > 0 && numMarkers != static_cast<double>(count))
    notes_.push_back(format("NumMarkers says %.15g but the columns hold %zu markers", numMarkers, count));
  double f = 1.0;
  if (units.empty()) {
  } else if ((f = unitFactor(units)) == 0) {
    notes_.push_back(format("Units %s not recognised; assumed mm", excerpt(units).c_str()));
    f = 1.0;
    units.clear();
  }
  layout.columnFactor.assign(layout.markers, f);
  RowsResult rows;
  if (!parseRows(lines, layout, delim, false, clampCount(numFrames), rows, err,
                 hasPending ? &pending : nullptr))
    return err;
  if (numFrames > 0 && static_cast<double>(rows.frames) != numFrames)
    notes_.push_back(format("NumFrames says %.15g but the file holds %zu frames; read %zu", numFrames, rows.frames,
                            rows.frames));
  // Rate: DataRate, unless the Time column contradicts it and agrees with CameraRate.
  double tr = rateFromTimes(rows);
  double rate = dataRate;
  auto close = [](double a, double b) { return a > 0 && b > 0 && std::fabs(a - b) <= 5e-3 * b; };
  if (tr > 0 && dataRate > 0 && !close(tr, dataRate)) {
    rate = close(tr, cameraRate) ? cameraRate : tr;
    notes_.push_back(format("DataRate %g Hz disagrees with the Time column (step %.6g s = %g Hz)%s; used %g Hz",
                            dataRate, 1.0 / tr, tr,
                            close(tr, cameraRate) ? format(" which agrees with CameraRate %g", cameraRate).c_str() : "",
                            rate));
  } else if (dataRate > 0 && cameraRate > 0 && !close(dataRate, cameraRate)) {
    notes_.push_back(format("DataRate %g Hz differs from CameraRate %g Hz; used DataRate", dataRate, cameraRate));
  }
  if (!(rate > 0)) rate = tr;
  return finish("trc", layout, rows, rate, units, namesLine.number);
}

const TextDialect kTrc = {
    "trc",
    [](std::string_view t, std::string_view firstCell) {
      (void)t;
      (void)firstCell;
      return istartsWith(t, "PathFileType");
    },
    [](const TextInput& in, Lines& lines, const Line& firstLine) { return TrcReader(in).read(lines, firstLine); }};

}  // namespace text_detail
}  // namespace jointfit
