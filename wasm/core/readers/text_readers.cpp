// Text readers: Vicon Nexus CSV, Qualisys TSV, Motion Analysis CSV, OptiTrack Motive CSV,
// OpenSim TRC and bare marker CSV, one file each under text/, over the shared row engine
// (text/row_engine.h). The format is detected from the content: the first non-blank line goes
// through kTextDialects in order, and the first dialect that it opens reads the file.
//
// To add a dialect: its file under text/ (a RowEngine subclass and its TextDialect), one line in
// row_engine.h and one in kTextDialects, its tests and docs/formats.md.
#include <exception>
#include <new>
#include <string>
#include <string_view>

#include "readers/reader_util.h"
#include "readers/recording.h"
#include "readers/text/row_engine.h"
#include "trial/gaps.h"

namespace jointfit {
namespace {

using namespace readers_detail;
using namespace text_detail;

/// Detection table, tried in order; the bare CSV (last) takes whatever the others do not.
const TextDialect* const kTextDialects[] = {&kTrc, &kViconCsv, &kOptitrackCsv, &kMotionAnalysisCsv, &kQualisysTsv,
                                            &kBareCsv};

ReadOutcome readTextInput(const TextInput& in) {
  if (in.n == 0) return fail("empty", "the file is empty (0 bytes)", 0);
  Lines lines = in.source ? Lines(*in.source, in.windowBytes) : Lines(in.b, in.n);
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
                         in.fileName.empty() ? "input" : in.fileName.c_str(), first.number, u),
                  first.offset);
  }
  std::string_view t = trim(first.text);
  std::size_t firstCellEnd = t.find_first_of(",\t;");
  std::string_view firstCell = trim(t.substr(0, firstCellEnd));
  for (const TextDialect* d : kTextDialects)
    if (d->opens(t, firstCell)) return d->read(in, lines, first);
  return kBareCsv.read(in, lines, first);  // not reached: the bare CSV opens anything
}

// Every reader gives the missing samples per marker (Recording::missingPerMarker); the C3D reader
// counts them while decoding, the text dialects here once the trial is complete.
ReadOutcome withGapCounts(ReadOutcome r) {
  if (r.ok) r.recording.missingPerMarker = gapSummary(r.recording.trial);
  return r;
}

}  // namespace

ReadOutcome readText(const char* bytes, std::size_t size, const std::string& fileName, const ProgressFn& progress) {
  return readers_detail::guardedRead("the text file", [&]() -> ReadOutcome {
    if (!bytes && size) return fail("invalid-input", "null byte pointer", 0);
    return withGapCounts(readTextInput(TextInput{bytes, size, fileName, progress}));
  });
}

ReadOutcome readText(const ByteSource& source, const std::string& fileName, const ProgressFn& progress,
                     const ReadOptions& options) {
  return readers_detail::guardedRead("the text file", [&]() -> ReadOutcome {
    return withGapCounts(readTextInput(TextInput{nullptr, source.size(), fileName, progress, &source, options.windowBytes}));
  });
}

}  // namespace jointfit
