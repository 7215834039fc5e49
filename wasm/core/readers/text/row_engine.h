// The row engine shared by the text dialects (one file each beside this one): lines of the byte
// span, header cells, the column layout of a data row, and the one-pass parse of the data rows
// into the Trial (cells are views into the bytes, numbers parsed in place, so the only large
// allocation is the output, reserved once when the frame count is known).
//
// A dialect (vicon_csv.cpp, ...) reads its header with Lines / RowEngine::split, fills a Layout
// (which column is which marker coordinate, frame number or time), then calls parseRows and
// finish. text_readers.cpp detects the dialect from the first line with kTextDialects.
#pragma once
#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <string>
#include <string_view>
#include <vector>

#include "readers/reader_util.h"
#include "readers/recording.h"

namespace jointfit {
namespace text_detail {

constexpr std::size_t kMaxColumns = 300000;  // header cells per line (100 000 markers)

struct Line {
  std::string_view text;
  std::size_t number = 0;  // 1-based
  std::size_t offset = 0;  // byte offset of the line start
};

/// The lines of the byte span (LF, CRLF or classic Mac CR), after a UTF-8 byte-order mark.
///
/// Over a ByteSource the bytes come through windows (ReadOptions::windowBytes): a line that runs past
/// a window's end is carried into the next one, so a line's text is always contiguous. While a
/// dialect reads its header every window is kept (it may hold views of earlier lines); once
/// rowsOnly() is called (the data rows, parsed one line at a time) a refill drops the windows
/// behind, so the file is never held whole.
class Lines {
 public:
  Lines(const char* b, std::size_t n) : p_(b), end_(b + n), base_(b), n_(n) { start(b, n); }
  Lines(const ByteSource& source, std::size_t windowBytes)
      : n_(source.size()), src_(&source), window_(std::max<std::size_t>(windowBytes, 1)) {
    refill(std::max<std::size_t>(window_, 65536));  // the line-end probe below looks at 64 KiB
    start(p_, static_cast<std::size_t>(end_ - p_));
  }
  bool next(Line& out) {
    const char* nl;
    while (true) {
      nl = p_ < end_ ? static_cast<const char*>(std::memchr(p_, eol_, static_cast<std::size_t>(end_ - p_))) : nullptr;
      if (nl || !src_ || fetched_ >= n_) break;
      refill(window_);  // the line goes on past this window (or the window is used up)
    }
    if (p_ >= end_) return false;
    const char* le = nl ? nl : end_;
    const char* te = le;
    if (te > p_ && te[-1] == '\r') --te;
    out.text = std::string_view(p_, static_cast<std::size_t>(te - p_));
    out.offset = position();
    out.number = ++line_;
    p_ = nl ? nl + 1 : end_;
    return true;
  }
  /// Byte offset in the file of the next line.
  std::size_t position() const { return offset_ + static_cast<std::size_t>(p_ - base_); }
  std::size_t lineNumber() const { return line_; }
  /// From here on only the current line's text must stay valid (see the class comment).
  void rowsOnly() { rowsOnly_ = true; }
  /// Lines from here to the end of the file (line ends, plus a last line without one): an upper
  /// bound on the data rows, so that the output can be reserved once, exactly, with no slack and
  /// no regrowth. Over a source the rest of the file is scanned through one scratch window
  /// (nothing kept); the position does not move.
  std::size_t linesAhead() const {
    std::size_t count = 0;
    char last = 0;
    auto scan = [&](const char* b, const char* e) {
      for (const char* q = b; q < e; ++q) {
        q = static_cast<const char*>(std::memchr(q, eol_, static_cast<std::size_t>(e - q)));
        if (!q) break;
        ++count;
      }
      if (e > b) last = e[-1];
    };
    scan(p_, end_);
    if (src_ && fetched_ < n_) {
      std::vector<char> w(std::min(window_, n_ - fetched_));
      for (std::size_t at = fetched_; at < n_; at += w.size()) {
        const std::size_t len = std::min(w.size(), n_ - at);
        src_->copy(at, len, reinterpret_cast<std::uint8_t*>(w.data()));
        scan(w.data(), w.data() + len);
      }
    }
    return count + (last != 0 && last != eol_ ? 1 : 0);
  }

 private:
  void start(const char* b, std::size_t n) {
    if (n >= 3 && static_cast<unsigned char>(b[0]) == 0xef && static_cast<unsigned char>(b[1]) == 0xbb &&
        static_cast<unsigned char>(b[2]) == 0xbf)
      p_ += 3;  // UTF-8 byte-order mark
    // classic Mac OS line ends (CR only): no LF in the first 64 KiB but a CR
    std::size_t probe = std::min<std::size_t>(n, 65536);
    if (probe && !std::memchr(b, '\n', probe) && std::memchr(b, '\r', probe)) eol_ = '\r';
  }
  /// Next window: the unread tail of this one, then the next bytes of the source.
  void refill(std::size_t window) {
    const std::size_t tail = static_cast<std::size_t>(end_ - p_);
    const std::size_t more = std::min(n_ - fetched_, std::max(window, tail));
    std::vector<char> w(tail + more);
    if (tail) std::memcpy(w.data(), p_, tail);
    src_->copy(fetched_, more, reinterpret_cast<std::uint8_t*>(w.data()) + tail);
    offset_ = fetched_ - tail;
    fetched_ += more;
    if (rowsOnly_) windows_.clear();
    windows_.push_back(std::move(w));
    base_ = p_ = windows_.back().data();
    end_ = p_ + windows_.back().size();
  }

  const char* p_ = nullptr;
  const char* end_ = nullptr;
  const char* base_ = nullptr;  ///< file byte offset_ is at base_
  std::size_t offset_ = 0;
  std::size_t n_ = 0;            ///< bytes in the file
  const ByteSource* src_ = nullptr;
  std::size_t window_ = 0;
  std::size_t fetched_ = 0;      ///< bytes of the source copied so far
  std::vector<std::vector<char>> windows_;
  bool rowsOnly_ = false;
  std::size_t line_ = 0;
  char eol_ = '\n';
};

/// Splits a header line into trimmed cells (quotes removed, "" kept as is). False when the line
/// has more than kMaxColumns cells.
bool splitCells(std::string_view line, char delim, std::vector<std::string_view>& cells);

/// A label from a header cell: "" (a quoted quote) becomes ", then cleanText.
std::string labelText(std::string_view cell);
bool allEmpty(const std::vector<std::string_view>& cells);
bool isNumber(std::string_view s, double& v);
bool isAxis(std::string_view s, char axis);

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

/// Rate from a time column: (n-1)/(t_last - t_first), snapped to 3 decimals when that close.
double rateFromTimes(const RowsResult& rows);

/// What a text read starts from.
struct TextInput {
  const char* b;  ///< the bytes, or null with a source
  std::size_t n;
  const std::string& fileName;
  const ProgressFn& progress;
  const ByteSource* source = nullptr;
  std::size_t windowBytes = 0;
};

/// State of one text read shared by a dialect and the row engine: the input, the notes so far,
/// and the cells of the last line split.
class RowEngine {
 public:
  explicit RowEngine(const TextInput& in) : b_(in.b), n_(in.n), fileName_(in.fileName), progress_(in.progress) {}

 protected:
  const char* b_;
  std::size_t n_;
  const std::string& fileName_;
  const ProgressFn& progress_;
  std::vector<std::string> notes_;
  std::vector<std::string_view> cells_;

  bool split(const Line& line, char delim, ReadOutcome& err) {
    if (splitCells(line.text, delim, cells_)) return true;
    err = readers_detail::fail("too-large",
                               readers_detail::format("line %zu has more than %zu columns", line.number, kMaxColumns),
                               line.offset);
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

/// One text dialect: its format name, whether a first line (trimmed, and its first cell) opens
/// a file of it, and its reader (given the lines after that first line, and the first line).
struct TextDialect {
  const char* format;
  bool (*opens)(std::string_view firstLine, std::string_view firstCell);
  ReadOutcome (*read)(const TextInput& in, Lines& lines, const Line& firstLine);
};

// The dialects, one file each (their header readers), in the order detection tries them.
extern const TextDialect kTrc;
extern const TextDialect kViconCsv;
extern const TextDialect kOptitrackCsv;
extern const TextDialect kMotionAnalysisCsv;
extern const TextDialect kQualisysTsv;
extern const TextDialect kBareCsv;  ///< last: opens anything

}  // namespace text_detail
}  // namespace jointfit
