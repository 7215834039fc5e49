// The row engine: header cells, the data-row parse and the Trial a text read ends with.
#include "readers/text/row_engine.h"

#include <algorithm>
#include <cmath>
#include <cstring>

namespace jointfit {
namespace text_detail {

using namespace readers_detail;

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


bool RowEngine::parseRows(Lines& lines, const Layout& layout, char delim, bool stopAtBlank,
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
  lines.rowsOnly();  // from here one line at a time: a windowed source may drop what is behind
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
      // No frame count in the header: reserve for the lines that remain (rows cannot be more),
      // so the output is never copied while it grows and holds no slack (in the wasm heap
      // reserved capacity is memory, not just address space).
      std::size_t values = std::min((lines.linesAhead() + 1) * width, maxValues);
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

ReadOutcome RowEngine::finish(const char* fmt, Layout& layout, RowsResult& rows, double rate,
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

}  // namespace text_detail
}  // namespace jointfit
