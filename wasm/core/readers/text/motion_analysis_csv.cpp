// Motion Analysis (Cortex / MAC3D) CSV export: the header; the rows go through the row engine.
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

class MotionAnalysisCsvReader : public RowEngine {
 public:
  using RowEngine::RowEngine;
  ReadOutcome read(Lines& lines, const Line& firstLine);
};

}  // namespace

// ---- Motion Analysis CSV ------------------------------------------------------------------------
// Frame number,N / First frame,F / Point frequency,R / Analog frequency,A / (blank) /
// Time,name,,,name,,, / s,mm,mm,mm,... / ,X,Y,Z,... / data
ReadOutcome MotionAnalysisCsvReader::read(Lines& lines, const Line& firstLine) {
  ReadOutcome err;
  Line line = firstLine;
  double claimed = 0, first = 1, rate = 0;
  bool haveFirst = false;
  bool ok = true;
  do {
    if (!split(line, ',', err)) return err;
    if (allEmpty(cells_)) continue;
    std::string_view key = cells_[0];
    double v = 0;
    bool num = cells_.size() > 1 && isNumber(cells_[1], v);
    if (iequals(key, "Frame number") || iequals(key, "Number of frames")) {
      if (num) claimed = v;
    } else if (iequals(key, "First frame")) {
      if (num) {
        first = v;
        haveFirst = true;
      }
    } else if (iequals(key, "Point frequency") || iequals(key, "Frequency")) {
      if (num) rate = v;
    } else if (iequals(key, "Analog frequency")) {
    } else {
      break;  // the names row
    }
  } while (lines.next(line));
  (void)ok;
  if (cells_.empty() || allEmpty(cells_)) return fail("truncated", "Motion Analysis CSV header without a names row", n_);
  const std::size_t namesLine = line.number;
  std::vector<std::string_view> names = cells_;
  std::vector<std::string> nameStore;
  Layout layout;
  std::vector<std::size_t> markerCols;
  for (std::size_t c = 0; c < names.size(); ++c) {
    std::string_view h = names[c];
    if (h.empty()) continue;
    if (iequals(h, "Time") || iequals(h, "Time (s)")) {
      layout.setSpecial(c, Layout::kTime);
    } else if (iequals(h, "Frame") || iequals(h, "Frame#") || iequals(h, "Frame number")) {
      layout.setSpecial(c, Layout::kFrame);
    } else {
      layout.setMarker(c, labelText(h));
      markerCols.push_back(c);
    }
  }
  // units row and axis row (each optional)
  std::string units;
  Line pending;
  bool hasPending = false;
  for (int k = 0; k < 2; ++k) {
    if (!lines.next(line)) break;
    if (!split(line, ',', err)) return err;
    double v;
    std::size_t firstNonEmpty = 0;
    while (firstNonEmpty < cells_.size() && cells_[firstNonEmpty].empty()) ++firstNonEmpty;
    if (firstNonEmpty < cells_.size() && isNumber(cells_[firstNonEmpty], v)) {
      pending = line;
      hasPending = true;
      break;
    }
    if (!markerCols.empty() && markerCols[0] < cells_.size() && unitFactor(cells_[markerCols[0]]) > 0) {
      units = std::string(cells_[markerCols[0]]);
      layout.columnFactor.assign(layout.markers, 1.0);
      for (std::size_t m = 0; m < markerCols.size(); ++m) {
        double f = markerCols[m] < cells_.size() ? unitFactor(cells_[markerCols[m]]) : 0;
        layout.columnFactor[m] = f > 0 ? f : 1.0;
      }
    }
  }
  RowsResult rows;
  if (!parseRows(lines, layout, ',', false, clampCount(claimed), rows, err, hasPending ? &pending : nullptr))
    return err;
  if (!rows.haveFrameNumbers && haveFirst) {
    if (std::fabs(first) <= kMaxFrameNumber) {
      rows.firstFrameNumber = static_cast<long>(std::llround(first));
      rows.haveFrameNumbers = true;
    } else {
      notes_.push_back(format("\"First frame\" %g is out of range (|n| > 1e9); ignored", first));
    }
  }
  if (claimed > 0 && static_cast<double>(rows.frames) != claimed)
    notes_.push_back(format("\"Frame number\" says %.15g but the file holds %zu frames; read %zu", claimed,
                            rows.frames, rows.frames));
  double tr = rateFromTimes(rows);
  if (rate > 0 && tr > 0 && std::fabs(tr - rate) > 5e-3 * rate)
    notes_.push_back(format("Point frequency %g Hz disagrees with the Time column (%g Hz); used %g Hz", rate, tr, rate));
  if (!(rate > 0)) rate = tr;
  return finish("motion-analysis-csv", layout, rows, rate, units, namesLine);
}

const TextDialect kMotionAnalysisCsv = {
    "motion-analysis-csv",
    [](std::string_view t, std::string_view firstCell) {
      (void)t;
      (void)firstCell;
      return iequals(firstCell, "Frame number") || iequals(firstCell, "First frame") || iequals(firstCell, "Number of frames");
    },
    [](const TextInput& in, Lines& lines, const Line& firstLine) { return MotionAnalysisCsvReader(in).read(lines, firstLine); }};

}  // namespace text_detail
}  // namespace jointfit
