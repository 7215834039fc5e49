// Qualisys Track Manager TSV export: the header; the rows go through the row engine.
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

class QualisysTsvReader : public RowEngine {
 public:
  using RowEngine::RowEngine;
  ReadOutcome read(Lines& lines, const Line& firstLine);
};

}  // namespace

// ---- Qualisys TSV -----------------------------------------------------------------------------
ReadOutcome QualisysTsvReader::read(Lines& lines, const Line& firstLine) {
  ReadOutcome err;
  Line line = firstLine;
  double claimed = 0, rate = 0, declaredMarkers = -1;
  std::vector<std::string> markerNames;
  std::vector<Event> qualisysEvents;
  std::string units;
  bool ok = true;
  Line pending;
  bool hasPending = false, haveColumnHeader = false;
  std::vector<std::string_view> header;
  do {
    if (!split(line, '\t', err)) return err;
    if (allEmpty(cells_)) continue;
    double v;
    if (isNumber(cells_[0], v)) {
      pending = line;
      hasPending = true;
      break;
    }
    std::string_view key = cells_[0];
    if (iequals(key, "Frame") || iequals(key, "Sample")) {
      header = cells_;
      haveColumnHeader = true;
      break;
    }
    if (cells_.size() > 1) {
      if (iequals(key, "NO_OF_FRAMES")) isNumber(cells_[1], claimed);
      if (iequals(key, "FREQUENCY")) isNumber(cells_[1], rate);
      if (iequals(key, "NO_OF_MARKERS")) isNumber(cells_[1], declaredMarkers);
      if (iequals(key, "UNITS") || iequals(key, "LENGTH_UNIT")) units = std::string(cells_[1]);
      if (iequals(key, "EVENT") && cells_.size() >= 4) {
        double t;
        if (isNumber(cells_[3], t)) {
          Event ev;
          ev.label = labelText(cells_[1]);
          ev.timeS = t;
          qualisysEvents.push_back(std::move(ev));
        }
      }
      if (iequals(key, "MARKER_NAMES")) {
        markerNames.clear();
        for (std::size_t c = 1; c < cells_.size(); ++c)
          if (!cells_[c].empty()) markerNames.push_back(labelText(cells_[c]));
      }
    }
  } while (lines.next(line));
  (void)ok;
  const std::size_t headerLine = line.number;
  Layout layout;
  if (haveColumnHeader) {
    for (std::size_t c = 0; c < header.size(); ++c) {
      std::string_view h = header[c];
      if (iequals(h, "Frame") || iequals(h, "Sample")) {
        layout.setSpecial(c, Layout::kFrame);
      } else if (iequals(h, "Time")) {
        layout.setSpecial(c, Layout::kTime);
      } else if (h.size() >= 2 && h[h.size() - 2] == ' ' && isAxis(h.substr(h.size() - 1), 'X') &&
                 c + 2 < header.size()) {
        layout.setMarker(c, labelText(h.substr(0, h.size() - 2)));
        c += 2;
      }
    }
  } else if (hasPending) {
    // older QTM: no column header; the data row holds [Frame Time] then 3 values per marker
    if (!split(pending, '\t', err)) return err;
    std::size_t n = cells_.size();
    while (n > 0 && cells_[n - 1].empty()) --n;
    std::size_t m = markerNames.size();
    std::size_t start = (m > 0 && n == 3 * m + 2) ? 2 : 0;
    if (start == 2) {
      layout.setSpecial(0, Layout::kFrame);
      layout.setSpecial(1, Layout::kTime);
    }
    std::size_t count = m > 0 ? m : n / 3;
    if (count > kMaxColumns / 3) count = kMaxColumns / 3;
    for (std::size_t i = 0; i < count; ++i)
      layout.setMarker(start + 3 * i, i < markerNames.size() ? markerNames[i] : std::string());
  } else {
    return fail("empty", "Qualisys TSV header without data rows", n_);
  }
  if (declaredMarkers >= 0 && declaredMarkers != static_cast<double>(layout.markers))
    notes_.push_back(format("NO_OF_MARKERS says %.15g but the columns hold %zu markers", declaredMarkers,
                            layout.markers));
  double f = 1.0;
  if (!units.empty()) {
    f = unitFactor(units);
    if (f == 0) {
      notes_.push_back(format("unit %s is not a length unit; assumed mm", excerpt(units).c_str()));
      f = 1.0;
      units.clear();
    }
    layout.columnFactor.assign(layout.markers, f);
  }
  RowsResult rows;
  if (!parseRows(lines, layout, '\t', false, clampCount(claimed), rows, err,
                 hasPending ? &pending : nullptr))
    return err;
  if (claimed > 0 && static_cast<double>(rows.frames) != claimed)
    notes_.push_back(format("NO_OF_FRAMES says %.15g but the file holds %zu frames; read %zu", claimed, rows.frames,
                            rows.frames));
  // QTM writes gaps as 0, 0, 0 in TSV exports
  std::size_t zeros = 0;
  for (std::size_t i = 0; i + 2 < rows.xyz.size(); i += 3)
    if (rows.xyz[i] == 0 && rows.xyz[i + 1] == 0 && rows.xyz[i + 2] == 0) {
      rows.xyz[i] = rows.xyz[i + 1] = rows.xyz[i + 2] = kNaN;
      ++zeros;
    }
  if (zeros) notes_.push_back(format("%zu samples were exactly (0, 0, 0), how QTM writes gaps; read as missing", zeros));
  ReadOutcome out = finish("qualisys-tsv", layout, rows, rate, units, headerLine);
  if (out.ok) {
    for (auto& ev : qualisysEvents) ev.frame = eventFrame(ev.timeS, out.recording.trial.rateHz);
    out.recording.events = std::move(qualisysEvents);
  }
  return out;
}

const TextDialect kQualisysTsv = {
    "qualisys-tsv",
    [](std::string_view t, std::string_view firstCell) {
      (void)t;
      (void)firstCell;
      return iequals(firstCell, "NO_OF_FRAMES") || iequals(firstCell, "NO_OF_CAMERAS") || iequals(firstCell, "NO_OF_MARKERS") ||
               iequals(firstCell, "FREQUENCY") || iequals(firstCell, "MARKER_NAMES");
    },
    [](const TextInput& in, Lines& lines, const Line& firstLine) { return QualisysTsvReader(in).read(lines, firstLine); }};

}  // namespace text_detail
}  // namespace jointfit
