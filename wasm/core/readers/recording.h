// Readers: bytes of a motion-capture file -> Recording (a Trial of markers in mm, plus what
// else the file says). Every reader parses from a byte span, never from a path, so the same code
// runs natively and in the browser. No function here throws, crashes, hangs or allocates more than
// the bytes can hold: a malformed file yields ReadOutcome{ok = false, error = {code, message}}
// where the message names what is wrong and where (byte offset or line number).
//
// Formats (docs/formats.md has the details and the list of real files tested):
//   "c3d"                  C3D, Intel / DEC / MIPS, int16 or float storage
//   "vicon-csv"            Vicon Nexus CSV export ("Trajectories" block)
//   "qualisys-tsv"         Qualisys Track Manager TSV export
//   "motion-analysis-csv"  Motion Analysis (Cortex / MAC3D) CSV export
//   "optitrack-csv"        OptiTrack Motive CSV export (Marker-type Position columns)
//   "trc"                  OpenSim / Motion Analysis TRC (tab or comma delimited)
//   "csv"                  bare CSV of marker columns (NAME_X,NAME_Y,NAME_Z or names over X,Y,Z)
//
// Conventions:
//   - Trial coordinates are millimetres; the file's unit is converted ("m" x1000, "cm" x10,
//     "dm" x100) and reported in sourceUnits. No unit in the file => mm, with a note.
//   - NaN = missing sample (C3D negative residual word, any non-finite coordinate, empty cell).
//   - Labels are trimmed, bytes that are not printable UTF-8 become '?', blank labels are named
//     "M001"... (1-based point index), duplicates get "_2", "_3"... (with a note).
//   - Event frame = round(time x rate) + 1 (c3d.org: time 0 s is file frame 1), a file frame
//     number comparable with trial.firstFrame.
//   - C3D model outputs (labels listed in POINT:ANGLES/FORCES/MOMENTS/POWERS/SCALARS) go to
//     modelOutputs in the file's own units (deg, N, Nmm, W, ...), never converted, never markers.
#pragma once
#include <cstddef>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "readers/c3d/writer.h"
#include "trial/trial.h"

namespace jointfit {

struct Event {
  std::string label;    ///< e.g. "Foot Strike", or a 4-char C3D header label like "RHS"
  std::string context;  ///< e.g. "Left"; "" when the file gives none
  double timeS = 0.0;   ///< seconds, time 0 = file frame 1
  int frame = 0;        ///< file frame number = round(timeS * rateHz) + 1
};

struct Recording {
  std::string format;  ///< "c3d", "vicon-csv", "qualisys-tsv", "motion-analysis-csv",
                       ///< "optitrack-csv", "trc", "csv"
  Trial trial;         ///< markers only, mm
  std::string sourceUnits;               ///< unit as the file stated it ("mm", "m", "cm"), "" if none
  std::vector<std::string> subjects;     ///< distinct "Subject:" label prefixes, in order seen
  Trial modelOutputs;                    ///< C3D angles/forces/moments/powers/scalars, same frames
  std::vector<std::string> modelOutputKinds;  ///< per modelOutputs column: "angle", "force",
                                              ///< "moment", "power", "scalar"
  std::vector<Event> events;
  std::vector<std::string> notes;  ///< non-fatal things the user should know

  // C3D extras, per trial sample (frames x markers, frame-major); empty for text formats.
  std::vector<float> residual;             ///< low byte of the residual word x |POINT:SCALE|; -1 = invalid
  std::vector<std::uint8_t> cameraMask;    ///< high byte of the residual word (0 when invalid)
  std::size_t invalidSamples = 0;    ///< C3D: samples (markers + model outputs) with a negative residual
  std::size_t nonFiniteSamples = 0;  ///< samples with an ordinary residual but a non-finite coordinate
  /// Missing samples per trial marker (NaN in trial.xyz), equal to gapSummary(trial)
  /// (trial/gaps.h): the C3D reader counts them while decoding, the text readers after.
  std::vector<int> missingPerMarker;
  int analogChannels = 0;
  double analogRateHz = 0;
};

/// Stable machine-readable codes (the list: util/error_codes.h): "empty", "truncated", "not-c3d",
/// "bad-header", "too-large", "no-markers", "unknown-format", "bad-number", "out-of-memory",
/// "invalid-input" (a null byte pointer) and "unexpected-error" (a reader bug; never expected).
/// A malformed C3D parameter is not fatal: it is skipped with a note.
struct ReadError {
  std::string code;
  std::string message;  ///< says what is wrong and where (byte offset or line number)
  std::size_t offset = 0;  ///< byte offset in the input (text: of the offending line)
};

struct ReadOutcome {
  bool ok = false;
  Recording recording;
  ReadError error;
};

/// Called with a fraction in [0, 1], at most ~100 times per read; may be empty.
using ProgressFn = std::function<void(double)>;

/// What a read keeps besides the markers.
struct ReadOptions {
  /// C3D: fill Recording::residual and cameraMask (frames x markers each). The page does not
  /// use them and leaves them out, which saves 5 bytes per sample of memory and time.
  bool sampleExtras = true;
  /// Reading through a ByteSource: bytes per window (C3D frames; text data rows). Small windows
  /// are for the tests and fuzzers, which check that the result never depends on it.
  std::size_t windowBytes = std::size_t(4) << 20;
};

/// The bytes of a file that need not all be in memory at once. The binding implements it over
/// the page's buffer, so that a large C3D file is decoded from a small window into the trial
/// and never copied whole into the wasm heap.
class ByteSource {
 public:
  virtual ~ByteSource() = default;
  virtual std::size_t size() const = 0;
  /// Copies bytes [offset, offset + length) of the file, a range inside it, to dst.
  virtual void copy(std::size_t offset, std::size_t length, std::uint8_t* dst) const = 0;
};

ReadOutcome readC3d(const std::uint8_t* bytes, std::size_t size, const ProgressFn& progress = {});
ReadOutcome readC3d(const std::uint8_t* bytes, std::size_t size, const ProgressFn& progress,
                    const ReadOptions& options);
/// The same result as readC3d on the whole file, holding only its header, parameter section
/// and a window of a few MB of frames at a time.
ReadOutcome readC3d(const ByteSource& source, const ProgressFn& progress = {}, const ReadOptions& options = {});
/// Detects which text format from the content (fileName is only a hint for error messages).
ReadOutcome readText(const char* bytes, std::size_t size, const std::string& fileName,
                     const ProgressFn& progress = {});
/// C3D by content (file-header byte 1 == 0x50 and a parameter section with a processor byte
/// 84..86, including the Qualisys/Sample08 parameter header with bytes 0-1 = 0), else text.
ReadOutcome readAny(const std::uint8_t* bytes, std::size_t size, const std::string& fileName,
                    const ProgressFn& progress = {});
/// The same as readText on the whole file, through windows of a few MB (the header's lines are
/// kept until the data rows start; then only the window being parsed).
ReadOutcome readText(const ByteSource& source, const std::string& fileName, const ProgressFn& progress = {},
                     const ReadOptions& options = {});
/// readAny over a source: the same result as readAny on the bytes, holding the file's header
/// and a window of it at a time, never the whole file.
ReadOutcome readAny(const ByteSource& source, const std::string& fileName, const ProgressFn& progress = {},
                    const ReadOptions& options = {});
/// True when the bytes look like a C3D file (the test readAny uses).
bool looksLikeC3d(const std::uint8_t* bytes, std::size_t size);

/// Vicon Nexus-style CSV ("Trajectories", rate, names, Frame/Sub Frame/X/Y/Z, units "mm", data):
/// values %.4f mm, missing samples as empty cells, rate with 17 significant digits. readText reads
/// it back as the same Trial (labels, frames, firstFrame, rate, values to 1e-4 mm, NaN pattern).
std::string writeCsv(const Trial& trial);
/// OpenSim TRC (PathFileType 4, tab-delimited, Units mm, Frame#/Time, X1 Y1 Z1 row, blank line,
/// data; time of row i = i / rate). Values %.4f mm, missing samples as empty cells.
std::string writeTrc(const Trial& trial);

// writeC3d and C3dWriteOptions: readers/c3d/writer.h (included above).

}  // namespace jointfit
