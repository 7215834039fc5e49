// Vicon Nexus CSV export: the header; the rows go through the row engine.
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

class ViconCsvReader : public RowEngine {
 public:
  using RowEngine::RowEngine;
  ReadOutcome read(Lines& lines, const Line& firstLine);
};

}  // namespace

// ---- Vicon Nexus CSV --------------------------------------------------------------------------
// Trajectories / rate / names row (subject-prefixed, one name per 3 columns) / Frame,Sub Frame,
// X,Y,Z,... / units row mm,mm,... / data / blank line / next block.
ReadOutcome ViconCsvReader::read(Lines& lines, const Line& firstLine) {
  ReadOutcome err;
  Line line = firstLine;
  bool ok = split(line, ',', err);
  if (!ok) return err;
  // Blocks before "Trajectories" are skipped, except "Events" (Subject,Context,Name,Time (s),...)
  std::vector<Event> events;
  while (!(cells_.size() > 0 && iequals(cells_[0], "Trajectories"))) {
    bool inEvents = cells_.size() > 0 && iequals(cells_[0], "Events");
    if (!lines.next(line))
      return fail("no-markers", "Vicon CSV without a \"Trajectories\" block (only devices or model outputs)", n_);
    if (!split(line, ',', err)) return err;
    if (inEvents && cells_.size() >= 4 && iequals(cells_[2], "Name")) {
      std::size_t contextCol = 1, nameCol = 2, timeCol = 3;
      while (lines.next(line)) {
        if (!split(line, ',', err)) return err;
        double t;
        if (allEmpty(cells_) || cells_.size() <= timeCol || !isNumber(cells_[timeCol], t)) break;
        Event ev;
        ev.label = labelText(cells_[nameCol]);
        ev.context = labelText(cells_[contextCol]);
        ev.timeS = t;
        events.push_back(std::move(ev));
      }
    }
  }
  const std::size_t blockLine = line.number;
  if (!nextNonBlank(lines, line, ',', err, ok)) return ok ? fail("truncated", format("nothing after \"Trajectories\" (line %zu)", blockLine), n_) : err;
  double rate = 0;
  if (!isNumber(cells_[0], rate) || !(rate >= 0))
    return fail("bad-header", format("line %zu: expected the frame rate after \"Trajectories\", found %s",
                                     line.number, excerpt(cells_[0]).c_str()),
                line.offset);
  if (!nextNonBlank(lines, line, ',', err, ok)) return ok ? fail("truncated", format("no marker names after line %zu", blockLine + 1), n_) : err;
  std::vector<std::string> names;
  std::vector<std::size_t> nameCols;
  for (std::size_t c = 0; c < cells_.size(); ++c)
    if (!cells_[c].empty()) {
      names.push_back(labelText(cells_[c]));
      nameCols.push_back(c);
    }
  const std::size_t namesLine = line.number;
  if (!lines.next(line)) return fail("truncated", format("no Frame/Sub Frame/X/Y/Z row after line %zu", namesLine), n_);
  if (!split(line, ',', err)) return err;
  std::vector<std::string_view> axis = cells_;
  if (axis.empty() || !istartsWith(axis[0], "Frame"))
    return fail("bad-header", format("line %zu: expected \"Frame,Sub Frame,X,Y,Z,...\", found %s", line.number,
                                     excerpt(line.text).c_str()),
                line.offset);
  Layout layout;
  layout.setSpecial(0, Layout::kFrame);
  for (std::size_t i = 0; i < names.size(); ++i) {
    std::size_t c = nameCols[i];
    if (c < 1) continue;
    layout.setMarker(c, names[i]);
  }
  // units row (optional)
  Line unitsLine;
  std::string units;
  bool haveUnits = false;
  Line pending;
  bool hasPending = false;
  if (lines.next(unitsLine)) {
    if (!split(unitsLine, ',', err)) return err;
    double v;
    if (!cells_.empty() && !isNumber(cells_[0], v) && !allEmpty(cells_)) {
      haveUnits = true;
    } else if (allEmpty(cells_) || isNumber(cells_[0], v)) {
      pending = unitsLine;
      hasPending = !allEmpty(cells_);
    }
  }
  if (haveUnits) {
    layout.columnFactor.assign(layout.markers, 1.0);
    bool mixed = false;
    for (std::size_t i = 0, m = 0; i < names.size(); ++i) {
      std::size_t c = nameCols[i];
      if (c < 1) continue;
      std::string u = c < cells_.size() ? std::string(cells_[c]) : std::string();
      if (units.empty()) units = u;
      mixed = mixed || u != units;
      double f = unitFactor(u);
      if (f == 0) {
        if (!u.empty())
          notes_.push_back(format("unit %s of marker %s is not a length unit; assumed mm", excerpt(u).c_str(),
                                  names[i].c_str()));
        f = 1.0;
      }
      layout.columnFactor[m++] = f;
    }
    if (mixed) notes_.push_back("the units row mixes length units; each marker was converted with its own");
    if (unitFactor(units) == 0) units.clear();
  }
  RowsResult rows;
  if (!parseRows(lines, layout, ',', true, 0, rows, err, hasPending ? &pending : nullptr)) return err;
  ReadOutcome out = finish("vicon-csv", layout, rows, rate, units, namesLine);
  if (out.ok) {
    for (auto& ev : events) ev.frame = eventFrame(ev.timeS, out.recording.trial.rateHz);
    out.recording.events = std::move(events);
  }
  return out;
}

const TextDialect kViconCsv = {
    "vicon-csv",
    [](std::string_view t, std::string_view firstCell) {
      (void)t;
      (void)firstCell;
      return iequals(firstCell, "Trajectories") || iequals(firstCell, "Devices") || iequals(firstCell, "Model Outputs") ||
               iequals(firstCell, "Joints") || iequals(firstCell, "Segments") || iequals(firstCell, "Events");
    },
    [](const TextInput& in, Lines& lines, const Line& firstLine) { return ViconCsvReader(in).read(lines, firstLine); }};

}  // namespace text_detail
}  // namespace jointfit
