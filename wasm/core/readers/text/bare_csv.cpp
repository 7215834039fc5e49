// bare CSV of marker columns: the header; the rows go through the row engine.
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

class BareCsvReader : public RowEngine {
 public:
  using RowEngine::RowEngine;
  ReadOutcome read(Lines& lines, const Line& firstLine);
};

}  // namespace

// ---- bare CSV --------------------------------------------------------------------------------
bool axisSuffix(std::string_view h, char axis, std::string_view& base) {
  if (h.size() < 3) return false;
  char s = h[h.size() - 2];
  if (!(s == '_' || s == ' ' || s == '.' || s == '-') || !isAxis(h.substr(h.size() - 1), axis)) return false;
  base = trim(h.substr(0, h.size() - 2));
  return !base.empty();
}

bool isFrameHeader(std::string_view h) {
  return iequals(h, "Frame") || iequals(h, "Frame#") || iequals(h, "Frames") || iequals(h, "Frame number") ||
         iequals(h, "Sample");
}
bool isTimeHeader(std::string_view h) {
  return iequals(h, "Time") || iequals(h, "Time (s)") || iequals(h, "Time(s)") || iequals(h, "t") ||
         iequals(h, "Time (Seconds)") || iequals(h, "time_s") || iequals(h, "Time [s]");
}

ReadOutcome BareCsvReader::read(Lines& lines, const Line& firstLine) {
  ReadOutcome err;
  std::size_t commas = 0, tabs = 0, semis = 0;
  for (char c : firstLine.text) {
    commas += c == ',';
    tabs += c == '\t';
    semis += c == ';';
  }
  const char delim = (tabs > commas && tabs >= semis) ? '\t' : (semis > commas ? ';' : ',');
  if (!split(firstLine, delim, err)) return err;
  std::vector<std::string_view> head = cells_;
  Layout layout;
  std::vector<std::size_t> markerCols;
  // (a) NAME_X, NAME_Y, NAME_Z columns
  for (std::size_t c = 0; c < head.size(); ++c) {
    std::string_view bx, by, bz;
    if (isFrameHeader(head[c])) {
      layout.setSpecial(c, Layout::kFrame);
    } else if (isTimeHeader(head[c])) {
      layout.setSpecial(c, Layout::kTime);
    } else if (c + 2 < head.size() && axisSuffix(head[c], 'X', bx) && axisSuffix(head[c + 1], 'Y', by) &&
               axisSuffix(head[c + 2], 'Z', bz) && bx == by && by == bz) {
      layout.setMarker(c, labelText(bx));
      markerCols.push_back(c);
      c += 2;
    }
  }
  std::size_t headerLine = firstLine.number;
  Line line;
  Line pending;
  bool hasPending = false;
  if (layout.markers == 0) {
    // (b) a names row over an X,Y,Z row
    if (!lines.next(line)) return fail("unknown-format", "one line of text that is not a known marker header", 0);
    if (!split(line, delim, err)) return err;
    std::vector<std::string_view> axes = cells_;
    Layout l2;
    markerCols.clear();
    std::string current;
    for (std::size_t c = 0; c < axes.size(); ++c) {
      if (c < head.size() && !head[c].empty()) current = labelText(head[c]);
      if (c + 2 < axes.size() && isAxis(axes[c], 'X') && axes[c].size() <= 3 && isAxis(axes[c + 1], 'Y') &&
          isAxis(axes[c + 2], 'Z')) {
        std::string name = c < head.size() ? labelText(head[c]) : std::string();
        l2.setMarker(c, name.empty() ? current : name);
        markerCols.push_back(c);
        c += 2;
      } else if (c < head.size() && axes[c].empty()) {
        if (isFrameHeader(head[c])) l2.setSpecial(c, Layout::kFrame);
        if (isTimeHeader(head[c])) l2.setSpecial(c, Layout::kTime);
      }
    }
    if (l2.markers == 0)
      return fail("unknown-format",
                  format("%s: line 1 %s is not a header this reader knows (Vicon \"Trajectories\", TRC "
                         "\"PathFileType\", Qualisys \"NO_OF_FRAMES\", Motion Analysis \"Frame number\", "
                         "OptiTrack \"Format Version\", NAME_X/NAME_Y/NAME_Z columns, or a names row over an X,Y,Z row)",
                         fileName_.empty() ? "text" : fileName_.c_str(), excerpt(firstLine.text).c_str()),
                  0);
    layout = std::move(l2);
    headerLine = line.number;
  }
  // optional units row
  std::string units;
  if (lines.next(line)) {
    if (!split(line, delim, err)) return err;
    double v;
    std::size_t fne = 0;
    while (fne < cells_.size() && cells_[fne].empty()) ++fne;
    if (fne < cells_.size() && !isNumber(cells_[fne], v) && markerCols[0] < cells_.size() &&
        unitFactor(cells_[markerCols[0]]) > 0) {
      units = std::string(cells_[markerCols[0]]);
      layout.columnFactor.assign(layout.markers, 1.0);
      for (std::size_t m = 0; m < markerCols.size(); ++m) {
        double f = markerCols[m] < cells_.size() ? unitFactor(cells_[markerCols[m]]) : 0;
        layout.columnFactor[m] = f > 0 ? f : 1.0;
      }
    } else {
      pending = line;
      hasPending = true;
    }
  }
  RowsResult rows;
  if (!parseRows(lines, layout, delim, false, 0, rows, err, hasPending ? &pending : nullptr)) return err;
  double rate = rateFromTimes(rows);
  return finish("csv", layout, rows, rate, units, headerLine);
}

const TextDialect kBareCsv = {
    "csv",
    [](std::string_view t, std::string_view firstCell) {
      (void)t;
      (void)firstCell;
      return true;  // the fallback: a header of NAME_X/NAME_Y/NAME_Z columns or names over X,Y,Z
    },
    [](const TextInput& in, Lines& lines, const Line& firstLine) { return BareCsvReader(in).read(lines, firstLine); }};

}  // namespace text_detail
}  // namespace jointfit
