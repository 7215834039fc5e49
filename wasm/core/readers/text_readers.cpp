// Text readers: Vicon Nexus CSV, Qualisys TSV, Motion Analysis CSV, OptiTrack Motive CSV,
// OpenSim TRC and bare marker CSV. The format is detected from the content; the data rows are
// parsed in one pass over the byte span (cells are views into it, numbers parsed in place), so
// the only large allocation is the output Trial, grown geometrically or reserved once the frame
// count is known.
#include <algorithm>
#include <cmath>
#include <cstring>
#include <exception>
#include <new>
#include <string>
#include <string_view>
#include <vector>

#include "readers/reader_util.h"
#include "readers/recording.h"

namespace jointfit {
namespace {

using namespace readers_detail;

constexpr std::size_t kMaxColumns = 300000;  // header cells per line (100 000 markers)

struct Line {
  std::string_view text;
  std::size_t number = 0;  // 1-based
  std::size_t offset = 0;  // byte offset of the line start
};

class Lines {
 public:
  Lines(const char* b, std::size_t n) : begin_(b), p_(b), end_(b + n) {
    if (n >= 3 && static_cast<unsigned char>(b[0]) == 0xef && static_cast<unsigned char>(b[1]) == 0xbb &&
        static_cast<unsigned char>(b[2]) == 0xbf)
      p_ += 3;  // UTF-8 byte-order mark
    // classic Mac OS line ends (CR only): no LF in the first 64 KiB but a CR
    std::size_t probe = std::min<std::size_t>(n, 65536);
    if (probe && !std::memchr(b, '\n', probe) && std::memchr(b, '\r', probe)) eol_ = '\r';
  }
  bool next(Line& out) {
    if (p_ >= end_) return false;
    const char* nl = static_cast<const char*>(std::memchr(p_, eol_, static_cast<std::size_t>(end_ - p_)));
    const char* le = nl ? nl : end_;
    const char* te = le;
    if (te > p_ && te[-1] == '\r') --te;
    out.text = std::string_view(p_, static_cast<std::size_t>(te - p_));
    out.offset = static_cast<std::size_t>(p_ - begin_);
    out.number = ++line_;
    p_ = nl ? nl + 1 : end_;
    return true;
  }
  std::size_t position() const { return static_cast<std::size_t>(p_ - begin_); }
  std::size_t lineNumber() const { return line_; }

 private:
  const char* begin_;
  const char* p_;
  const char* end_;
  std::size_t line_ = 0;
  char eol_ = '\n';
};

/// Splits a header line into trimmed cells (quotes removed, "" kept as is). False when the line
/// has more than kMaxColumns cells.
bool splitCells(std::string_view line, char delim, std::vector<std::string_view>& cells) {
  cells.clear();
  const char* p = line.data();
  const char* e = p + line.size();
  while (true) {
    if (cells.size() >= kMaxColumns) return false;
    const char* q = p;
    std::string_view cell;
    if (q < e && *q == '"') {
      const char* s = ++q;
      while (q < e && !(*q == '"' && (q + 1 >= e || q[1] != '"'))) q += (*q == '"') ? 2 : 1;
      if (q > e) q = e;
      cell = std::string_view(s, static_cast<std::size_t>(q - s));
      while (q < e && *q != delim) ++q;
    } else {
      while (q < e && *q != delim) ++q;
      cell = std::string_view(p, static_cast<std::size_t>(q - p));
    }
    cells.push_back(trim(cell));
    if (q >= e) break;
    p = q + 1;
  }
  return true;
}

/// A label from a header cell: "" (a quoted quote) becomes ", then cleanText.
std::string labelText(std::string_view cell) {
  if (cell.find("\"\"") == std::string_view::npos) return cleanText(cell);
  std::string s;
  for (std::size_t i = 0; i < cell.size(); ++i) {
    s.push_back(cell[i]);
    if (cell[i] == '"' && i + 1 < cell.size() && cell[i + 1] == '"') ++i;
  }
  return cleanText(s);
}

bool allEmpty(const std::vector<std::string_view>& cells) {
  for (auto c : cells)
    if (!c.empty()) return false;
  return true;
}

bool isNumber(std::string_view s, double& v) {
  return parseNumber(s.data(), s.data() + s.size(), v) == NumberKind::Value;
}

bool isAxis(std::string_view s, char axis) {
  return s.size() >= 1 && (s[0] == axis || s[0] == axis + ('a' - 'A'));
}

/// Where each column of a data row goes.
struct Layout {
  std::vector<std::int32_t> target;  // per column: 3*marker+axis, or kIgnore/kFrame/kTime
  std::size_t markers = 0;
  std::vector<std::string> labels;
  std::vector<double> columnFactor;  // per marker: unit factor (mm per file unit)
  static constexpr std::int32_t kIgnore = -1, kFrame = -2, kTime = -3;

  void ensure(std::size_t col) {
    if (target.size() <= col) target.resize(col + 1, kIgnore);
  }
  void setMarker(std::size_t firstCol, const std::string& label) {
    ensure(firstCol + 2);
    std::size_t m = markers++;
    for (std::size_t k = 0; k < 3; ++k) target[firstCol + k] = static_cast<std::int32_t>(3 * m + k);
    labels.push_back(label);
  }
  void setMarkerCols(std::size_t cx, std::size_t cy, std::size_t cz, const std::string& label) {
    ensure(std::max(cx, std::max(cy, cz)));
    std::size_t m = markers++;
    target[cx] = static_cast<std::int32_t>(3 * m);
    target[cy] = static_cast<std::int32_t>(3 * m + 1);
    target[cz] = static_cast<std::int32_t>(3 * m + 2);
    labels.push_back(label);
  }
  void setSpecial(std::size_t col, std::int32_t what) {
    ensure(col);
    target[col] = what;
  }
};

struct RowsResult {
  std::vector<double> xyz;
  std::size_t frames = 0;
  long firstFrameNumber = 1;
  bool haveFrameNumbers = false;
  double firstTime = 0, lastTime = 0;
  std::size_t timeCount = 0;
  std::size_t zeroTriplets = 0;
  std::string discontinuity;  // first non-consecutive frame number, as a note
  std::string badFrameNumber;  // first out-of-range frame number, as a note
};

class TextReader {
 public:
  TextReader(const char* b, std::size_t n, const std::string& fileName, const ProgressFn& progress)
      : b_(b), n_(n), fileName_(fileName), progress_(progress) {}

  ReadOutcome read();

 private:
  const char* b_;
  std::size_t n_;
  const std::string& fileName_;
  const ProgressFn& progress_;
  std::vector<std::string> notes_;
  std::vector<std::string_view> cells_;

  ReadOutcome readVicon(Lines& lines, const Line& firstLine);
  ReadOutcome readQualisys(Lines& lines, const Line& firstLine);
  ReadOutcome readMotionAnalysis(Lines& lines, const Line& firstLine);
  ReadOutcome readOptitrack(Lines& lines, const Line& firstLine);
  ReadOutcome readTrc(Lines& lines, const Line& firstLine);
  ReadOutcome readBareCsv(Lines& lines, const Line& firstLine);

  bool split(const Line& line, char delim, ReadOutcome& err) {
    if (splitCells(line.text, delim, cells_)) return true;
    err = fail("too-large", format("line %zu has more than %zu columns", line.number, kMaxColumns), line.offset);
    return false;
  }
  /// Next line that has a non-empty cell; false at the end.
  bool nextNonBlank(Lines& lines, Line& line, char delim, ReadOutcome& err, bool& splitOk) {
    while (lines.next(line)) {
      splitOk = split(line, delim, err);
      if (!splitOk) return false;
      if (!allEmpty(cells_)) return true;
    }
    return false;
  }

  /// Parses data rows until the end (or, with stopAtBlank, the first blank line / first row
  /// whose first cell is not a number). Returns false with err set on a bad number.
  bool parseRows(Lines& lines, const Layout& layout, char delim, bool stopAtBlank, std::size_t expectedFrames,
                 RowsResult& rows, ReadOutcome& err, const Line* pending = nullptr);

  ReadOutcome finish(const char* format, Layout& layout, RowsResult& rows, double rate,
                     const std::string& sourceUnits, std::size_t headerLine);
};

bool TextReader::parseRows(Lines& lines, const Layout& layout, char delim, bool stopAtBlank,
                           std::size_t expectedFrames, RowsResult& rows, ReadOutcome& err,
                           const Line* pending) {
  const std::size_t width = 3 * layout.markers;
  const std::size_t ncols = layout.target.size();
  const std::size_t maxValues = 8 * n_ + 65536;  // output can never outgrow the input by much
  if (expectedFrames > 0 && width > 0) {
    std::size_t bound = (n_ - std::min(n_, lines.position())) / std::max<std::size_t>(width, 1) + 2;
    std::size_t reserveFrames = std::min(expectedFrames, bound);
    if (reserveFrames * width <= maxValues) rows.xyz.reserve(reserveFrames * width);
  }
  const std::size_t progressStep = n_ / 100 + 1;
  std::size_t nextProgress = progressStep;
  long expectedFrame = 0;
  Line line;
  bool usePending = pending != nullptr;
  while (true) {
    if (usePending) {
      line = *pending;
      usePending = false;
    } else if (!lines.next(line)) {
      break;
    }
    if (progress_ && line.offset >= nextProgress) {
      progress_(static_cast<double>(line.offset) / static_cast<double>(n_));
      nextProgress = line.offset + progressStep;
    }
    const char* p = line.text.data();
    const char* e = p + line.text.size();
    // blank line (only delimiters and blanks)?
    {
      const char* s = p;
      while (s < e && (*s == delim || *s == ' ' || *s == '\t' || *s == '\r')) ++s;
      if (s == e) {
        if (stopAtBlank && rows.frames > 0) break;
        continue;
      }
    }
    if (rows.xyz.size() + width > maxValues) {
      err = fail("too-large",
                 format("line %zu: %zu frames x %zu markers would outgrow the %zu-byte input", line.number,
                        rows.frames + 1, layout.markers, n_),
                 line.offset);
      return false;
    }
    const std::size_t base = rows.xyz.size();
    rows.xyz.resize(base + width, kNaN);
    double* out = rows.xyz.data() + base;
    double frameNo = 0, timeV = 0;
    bool haveFrame = false, haveTime = false;
    std::size_t c = 0;
    while (c < ncols) {
      const char* q = p;
      const char* cb = p;
      const char* ce;
      if (q < e && *q == '"') {
        ++q;
        cb = q;
        while (q < e && *q != '"') ++q;
        ce = q;
        while (q < e && *q != delim) ++q;
      } else {
        while (q < e && *q != delim) ++q;
        ce = q;
      }
      const std::int32_t t = layout.target[c];
      if (t != Layout::kIgnore) {
        double v = 0;
        NumberKind k = parseNumber(cb, ce, v);
        if (k == NumberKind::Bad) {
          if (stopAtBlank && c == 0 && rows.frames > 0) {  // the next block's header
            rows.xyz.resize(base);
            return true;
          }
          err = fail("bad-number",
                     format("line %zu, column %zu: %s is not a number", line.number, c + 1,
                            excerpt(std::string_view(cb, static_cast<std::size_t>(ce - cb))).c_str()),
                     line.offset);
          return false;
        }
        if (k == NumberKind::Value) {
          if (t >= 0) {
            out[t] = v;
          } else if (t == Layout::kFrame) {
            frameNo = v;
            haveFrame = true;
          } else if (t == Layout::kTime) {
            timeV = v;
            haveTime = true;
          }
        }
      }
      ++c;
      if (q >= e) break;
      p = q + 1;
    }
    // a sample with any missing coordinate is missing; apply unit factors
    for (std::size_t m = 0; m < layout.markers; ++m) {
      double* s = out + 3 * m;
      if (std::isnan(s[0]) || std::isnan(s[1]) || std::isnan(s[2])) {
        s[0] = s[1] = s[2] = kNaN;
      } else {
        const double f = layout.columnFactor.empty() ? 1.0 : layout.columnFactor[m];
        if (f != 1.0) {
          s[0] *= f;
          s[1] *= f;
          s[2] *= f;
          if (!std::isfinite(s[0]) || !std::isfinite(s[1]) || !std::isfinite(s[2])) s[0] = s[1] = s[2] = kNaN;
        }
      }
    }
    if (haveFrame && !(std::fabs(frameNo) <= kMaxFrameNumber)) {
      if (rows.badFrameNumber.empty())
        rows.badFrameNumber = format("frame number %g at line %zu is out of range (|n| > 1e9); ignored", frameNo,
                                     line.number);
      haveFrame = false;
    }
    if (haveFrame) {
      long fn = static_cast<long>(std::llround(frameNo));
      if (rows.frames == 0) {
        rows.firstFrameNumber = fn;
        rows.haveFrameNumbers = true;
        expectedFrame = fn;
      } else if (fn != expectedFrame && rows.discontinuity.empty()) {
        rows.discontinuity = format("frame numbers are not consecutive (line %zu: expected %ld, found %ld); "
                                    "rows were kept in file order",
                                    line.number, expectedFrame, fn);
      }
      expectedFrame = fn + 1;
    }
    if (haveTime) {
      if (rows.timeCount == 0) rows.firstTime = timeV;
      rows.lastTime = timeV;
      ++rows.timeCount;
    }
    ++rows.frames;
    if (rows.frames == 1 && expectedFrames == 0 && width > 0) {
      // No frame count in the header: reserve for the rows the remaining bytes can hold at the
      // first row's length (+25 %), so the output is not copied while it grows. Untouched
      // capacity costs address space, not memory.
      std::size_t rowBytes = line.text.size() + 1;
      std::size_t estimate = (n_ - std::min(n_, lines.position())) / rowBytes * 5 / 4 + 16;
      std::size_t values = std::min((estimate + 1) * width, maxValues);
      if (values > rows.xyz.capacity()) rows.xyz.reserve(values);
    }
  }
  return true;
}

/// Rate from a time column: (n-1)/(t_last - t_first), snapped to 3 decimals when that close.
double rateFromTimes(const RowsResult& rows) {
  if (rows.timeCount < 2 || !(rows.lastTime > rows.firstTime)) return 0;
  double r = static_cast<double>(rows.timeCount - 1) / (rows.lastTime - rows.firstTime);
  double snapped = std::round(r * 1000.0) / 1000.0;
  if (std::fabs(r - snapped) <= 1e-5 * r) r = snapped;
  return r;
}

ReadOutcome TextReader::finish(const char* fmt, Layout& layout, RowsResult& rows, double rate,
                               const std::string& sourceUnits, std::size_t headerLine) {
  if (layout.markers == 0)
    return fail("no-markers", format("no marker columns found in the header (line %zu)", headerLine), 0);
  if (rows.frames == 0)
    return fail("empty", format("no data rows after the header (line %zu)", headerLine), n_);
  if (rows.frames > 2000000000u / std::max<std::size_t>(layout.markers, 1))
    return fail("too-large", "too many frames x markers", 0);
  ReadOutcome out;
  out.ok = true;
  Recording& rec = out.recording;
  rec.format = fmt;
  rec.sourceUnits = sourceUnits;
  Trial& t = rec.trial;
  t.frames = static_cast<int>(rows.frames);
  t.markers = static_cast<int>(layout.markers);
  t.xyz = std::move(rows.xyz);
  t.labels = std::move(layout.labels);
  finalizeLabels(t.labels, notes_, "marker");
  t.rateHz = rate > 0 && std::isfinite(rate) ? rate : 0;
  t.firstFrame = rows.haveFrameNumbers ? static_cast<int>(rows.firstFrameNumber) : 1;
  if (!rows.discontinuity.empty()) notes_.push_back(rows.discontinuity);
  if (!rows.badFrameNumber.empty()) notes_.push_back(rows.badFrameNumber);
  if (sourceUnits.empty()) notes_.push_back("the file states no length unit; assumed millimetres");
  if (t.rateHz == 0) notes_.push_back("the file gives no frame rate; rate left at 0");
  collectSubjects(t.labels, rec.subjects);
  rec.notes = std::move(notes_);
  if (progress_) progress_(1.0);
  return out;
}

// ---- Vicon Nexus CSV --------------------------------------------------------------------------
// Trajectories / rate / names row (subject-prefixed, one name per 3 columns) / Frame,Sub Frame,
// X,Y,Z,... / units row mm,mm,... / data / blank line / next block.
ReadOutcome TextReader::readVicon(Lines& lines, const Line& firstLine) {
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

// ---- Qualisys TSV -----------------------------------------------------------------------------
ReadOutcome TextReader::readQualisys(Lines& lines, const Line& firstLine) {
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

// ---- Motion Analysis CSV ------------------------------------------------------------------------
// Frame number,N / First frame,F / Point frequency,R / Analog frequency,A / (blank) /
// Time,name,,,name,,, / s,mm,mm,mm,... / ,X,Y,Z,... / data
ReadOutcome TextReader::readMotionAnalysis(Lines& lines, const Line& firstLine) {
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

// ---- OptiTrack Motive CSV -----------------------------------------------------------------------
// Format Version,1.23,...,Capture Frame Rate,120,Export Frame Rate,120,...,Length Units,Meters,...
// (blank) / ,Type,... / ,Name,... / ,ID,... / ,,Position,... / Frame,Time (Seconds),X,Y,Z,... / data
ReadOutcome TextReader::readOptitrack(Lines& lines, const Line& firstLine) {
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

// ---- TRC -----------------------------------------------------------------------------------------
ReadOutcome TextReader::readTrc(Lines& lines, const Line& firstLine) {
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

ReadOutcome TextReader::readBareCsv(Lines& lines, const Line& firstLine) {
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

ReadOutcome TextReader::read() {
  if (n_ == 0) return fail("empty", "the file is empty (0 bytes)", 0);
  Lines lines(b_, n_);
  Line first;
  bool found = false;
  while (lines.next(first)) {
    std::string_view t = trim(first.text);
    bool blank = true;
    for (char c : t) blank = blank && (c == ',' || c == '\t' || c == ';' || c == ' ');
    if (!blank) {
      found = true;
      break;
    }
  }
  if (!found) return fail("empty", "the file holds only blank lines", 0);
  // binary content (NUL or other control bytes) in the first line is not text
  for (char c : first.text) {
    unsigned char u = static_cast<unsigned char>(c);
    if (u < 0x09 || (u > 0x0d && u < 0x20 && u != 0x1b))
      return fail("unknown-format",
                  format("%s: line %zu holds binary bytes (0x%02x); not a text format this reader knows",
                         fileName_.empty() ? "input" : fileName_.c_str(), first.number, u),
                  first.offset);
  }
  std::string_view t = trim(first.text);
  std::size_t firstCellEnd = t.find_first_of(",\t;");
  std::string_view firstCell = trim(t.substr(0, firstCellEnd));
  if (istartsWith(t, "PathFileType")) return readTrc(lines, first);
  if (iequals(firstCell, "Trajectories") || iequals(firstCell, "Devices") || iequals(firstCell, "Model Outputs") ||
      iequals(firstCell, "Joints") || iequals(firstCell, "Segments") || iequals(firstCell, "Events"))
    return readVicon(lines, first);
  if (istartsWith(t, "Format Version")) return readOptitrack(lines, first);
  if (iequals(firstCell, "Frame number") || iequals(firstCell, "First frame") || iequals(firstCell, "Number of frames"))
    return readMotionAnalysis(lines, first);
  if (iequals(firstCell, "NO_OF_FRAMES") || iequals(firstCell, "NO_OF_CAMERAS") || iequals(firstCell, "NO_OF_MARKERS") ||
      iequals(firstCell, "FREQUENCY") || iequals(firstCell, "MARKER_NAMES"))
    return readQualisys(lines, first);
  return readBareCsv(lines, first);
}

}  // namespace

ReadOutcome readText(const char* bytes, std::size_t size, const std::string& fileName, const ProgressFn& progress) {
  try {
    if (!bytes && size) return fail("invalid-input", "null byte pointer", 0);
    TextReader reader(bytes, size, fileName, progress);
    return reader.read();
  } catch (const std::bad_alloc&) {
    return fail("out-of-memory", "out of memory while reading the text file", 0);
  } catch (const std::exception& e) {
    return fail("unexpected-error", std::string("unexpected error while reading the text file: ") + e.what(), 0);
  } catch (...) {
    return fail("unexpected-error", "unexpected error while reading the text file", 0);
  }
}

}  // namespace jointfit
