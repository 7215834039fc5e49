// Appending points to an existing C3D file: the original bytes come back unchanged (header
// words, every parameter, every point and analog sample, events) with extra points after the
// file's own, so a lab pipeline reads the same trial plus, e.g., virtual joint-centre markers.
// The file is read by the C3D reader; the parameter records its walk found are the ones
// rewritten, with the storage it decided (readers/c3d/reader.h), and numbers go through the
// codec of format.h.
#pragma once
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace jointfit {

/// Points to add: frames x count x 3 (frame-major), millimetres, NaN = missing (written with
/// the C3D "invalid" residual, -1). `frames` must equal the file's frame count as read.
struct AddedPoints {
  int frames = 0;
  std::vector<std::string> labels;        ///< one per point, unique, not already in the file
  std::vector<std::string> descriptions;  ///< one per point (or empty: blank)
  std::vector<double> xyz;
};

struct C3dAppendOutcome {
  bool ok = false;
  std::vector<std::uint8_t> bytes;
  std::string code;     ///< "invalid-input", "not-c3d", "unsupported", or a reader code
  std::string message;
  int samplesOutOfRange = 0;  ///< int16 files: added samples beyond +-32767 x scale (written missing)
};

/// The C3D `bytes` with `added` appended to every frame. Changed, and only these: header word 2
/// (points per frame) and word 9 (data block), the parameter-section block count, POINT:USED,
/// POINT:DATA_START, POINT:LABELS/LABELS2.. and POINT:DESCRIPTIONS/DESCRIPTIONS2.. (255 rows
/// each; rows padded to the widest label), and the frame stride of the data section. Every
/// other parameter record keeps its bytes; original samples are copied word for word; added
/// points are stored like the file's own (int16 x POINT:SCALE, or float; the file's processor
/// and POINT:UNITS), residual 0 (a computed point) or -1 (missing).
C3dAppendOutcome appendC3dPoints(const std::uint8_t* bytes, std::size_t size, const AddedPoints& added);

}  // namespace jointfit
