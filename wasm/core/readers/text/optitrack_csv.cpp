// OptiTrack Motive CSV export: the header; the rows go through the row engine.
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

class OptitrackCsvReader : public RowEngine {
 public:
  using RowEngine::RowEngine;
  ReadOutcome read(Lines& lines, const Line& firstLine);
};

}  // namespace

// ---- OptiTrack Motive CSV -----------------------------------------------------------------------
// Format Version,1.23,...,Capture Frame Rate,120,Export Frame Rate,120,...,Length Units,Meters,...
// (blank) / ,Type,... / ,Name,... / ,ID,... / ,,Position,... / Frame,Time (Seconds),X,Y,Z,... / data
ReadOutcome OptitrackCsvReader::read(Lines& lines, const Line& firstLine) {
  ReadOutcome err;
  if (!split(firstLine, ',', err)) return err;
  double captureRate = 0, exportRate = 0, claimed = 0;
  std::string units;
  for (std::size_t c = 0; c + 1 < cells_.size(); c += 2) {
    std::string_view k = cells_[c], v = cells_[c + 1];
    double x;
    if (iequals(k, "Capture Frame Rate") && isNumber(v, x)) captureRate = x;
    if (iequals(k, "Export Frame Rate") && isNumber(v, x)) exportRate = x;
    if (iequals(k, "Total Exported Frames") && isNumber(v, x)) claimed = x;
    if (iequals(k, "Length Units")) units = std::string(v);
  }
  std::vector<std::string> types, names, kinds;
  std::vector<std::string_view> axes;
  Line line;
  bool haveAxes = false;
  std::size_t axesLine = 0;
  while (lines.next(line)) {
    if (!split(line, ',', err)) return err;
    if (allEmpty(cells_)) continue;
    std::size_t labelCol = cells_[0].empty() ? 1 : 0;
    std::string_view key = labelCol < cells_.size() ? cells_[labelCol] : std::string_view();
    auto copyRow = [&](std::vector<std::string>& dst) {
      dst.clear();
      for (auto c : cells_) dst.push_back(labelText(c));
    };
    if (istartsWith(cells_[0], "Frame")) {
      axes = cells_;
      haveAxes = true;
      axesLine = line.number;
      break;
    }
    if (iequals(key, "Type")) {
      copyRow(types);
    } else if (iequals(key, "Name")) {
      copyRow(names);
    } else if (iequals(key, "ID")) {
      // not needed
    } else {
      bool kindRow = false;
      for (auto c : cells_) kindRow = kindRow || iequals(c, "Position") || iequals(c, "Rotation");
      if (kindRow) copyRow(kinds);
    }
  }
  if (!haveAxes) return fail("bad-header", "OptiTrack CSV without a \"Frame,Time,...\" column row", n_);
  Layout layout;
  layout.setSpecial(0, Layout::kFrame);
  if (axes.size() > 1) layout.setSpecial(1, Layout::kTime);
  for (std::size_t c = 2; c + 2 < axes.size(); ++c) {
    auto at = [](const std::vector<std::string>& v, std::size_t i) { return i < v.size() ? v[i] : std::string(); };
    if (!iequals(at(types, c), "Marker") || !iequals(at(kinds, c), "Position") || !isAxis(axes[c], 'X')) continue;
    // the Y and Z columns of the same marker follow
    std::string name = at(names, c);
    if (at(names, c + 1) != name || at(names, c + 2) != name || !isAxis(axes[c + 1], 'Y') || !isAxis(axes[c + 2], 'Z'))
      continue;
    layout.setMarker(c, name);
    c += 2;
  }
  std::string shortUnits;
  double f = 1.0;
  if (!units.empty()) {
    f = unitFactor(units);
    if (f == 1.0) shortUnits = "mm";
    if (f == 10.0) shortUnits = "cm";
    if (f == 1000.0) shortUnits = "m";
    if (f == 0) {
      notes_.push_back(format("Length Units %s not recognised; assumed mm", excerpt(units).c_str()));
      f = 1.0;
    }
  }
  layout.columnFactor.assign(layout.markers, f);
  RowsResult rows;
  if (!parseRows(lines, layout, ',', false, clampCount(claimed), rows, err))
    return err;
  if (claimed > 0 && static_cast<double>(rows.frames) != claimed)
    notes_.push_back(format("Total Exported Frames says %.15g but the file holds %zu frames; read %zu", claimed,
                            rows.frames, rows.frames));
  double rate = exportRate > 0 ? exportRate : captureRate;
  if (exportRate > 0 && captureRate > 0 && exportRate != captureRate)
    notes_.push_back(format("Export Frame Rate %g differs from Capture Frame Rate %g; used the export rate",
                            exportRate, captureRate));
  return finish("optitrack-csv", layout, rows, rate, shortUnits, axesLine);
}

const TextDialect kOptitrackCsv = {
    "optitrack-csv",
    [](std::string_view t, std::string_view firstCell) {
      (void)t;
      (void)firstCell;
      return istartsWith(t, "Format Version");
    },
    [](const TextInput& in, Lines& lines, const Line& firstLine) { return OptitrackCsvReader(in).read(lines, firstLine); }};

}  // namespace text_detail
}  // namespace jointfit
