// Writing C3D: a minimal standard file from a Trial, and the point samples of the data section
// (the append path stores its added points through the same functions).
#pragma once
#include <cstddef>
#include <cstdint>
#include <vector>

#include "readers/c3d/format.h"
#include "trial/trial.h"

namespace jointfit {

struct C3dWriteOptions {
  int processor = 84;           ///< 84 Intel, 85 DEC, 86 MIPS
  bool floatStorage = true;     ///< false: int16 scaled by intScale
  double intScale = 0.1;        ///< mm per count for int16 storage
  int analogChannels = 0;       ///< zero-filled analog channels (to exercise the frame stride)
  int analogSamplesPerFrame = 1;
};
/// A minimal standard C3D (header, POINT/ANALOG/TRIAL groups, data). Frames > 65535 are written
/// with POINT:FRAMES as float, POINT:LONG_FRAMES and TRIAL:ACTUAL_START/END_FIELD. Used by the
/// round-trip tests, the fuzz corpus and the benchmark.
std::vector<std::uint8_t> writeC3d(const Trial& trial, const C3dWriteOptions& options = {});

namespace c3d {

/// One point of a frame in float storage (16 bytes): x, y, z in the file's units, then the
/// residual word, 0 (a computed point) or -1 (missing, coordinates 0).
void writeFloatSample(std::uint8_t* dst, const double xyz[3], bool visible, Processor proc);
/// One point of a frame in int16 storage (8 bytes): the counts, then the residual word, 0 or
/// -1 (missing, counts 0).
void writeIntSample(std::uint8_t* dst, const long counts[3], bool visible, Processor proc);

}  // namespace c3d
}  // namespace jointfit
