// The C3D reader's account of a file's sections. readC3d (readers/recording.h) is the reader's
// public face; this is what the append path needs besides the Recording: where the parameter
// section is and which records the walk found there, and how the frames are stored, all as the
// reader decided them, so that a rewrite never decides any of it a second time.
#pragma once
#include <cstddef>
#include <cstdint>
#include <vector>

#include "readers/c3d/format.h"
#include "readers/c3d/parameters.h"
#include "readers/recording.h"

namespace jointfit {
namespace c3d {

struct Layout {
  Processor proc = Processor::Intel;
  std::size_t paramBlock = 0;          ///< header byte 0 (1-based block)
  std::size_t paramStart = 0;          ///< byte of the parameter section's 4-byte header
  std::size_t paramEnd = 0;            ///< the bound the walk used
  std::vector<ParameterRecord> records;  ///< the walk's records, in file order
  std::size_t headerPoints = 0;        ///< header word 2
  std::size_t analogPerFrame = 0;      ///< header word 3: analog values per point frame
  std::size_t points = 0;              ///< points per frame as read (markers + model outputs)
  std::size_t frames = 0;              ///< frames read
  bool isFloat = false;                ///< float storage (scale < 0), else int16 x absScale
  double absScale = 1;
  std::size_t word = 2;                ///< bytes per stored value
  std::size_t dataOff = 0;             ///< byte of the first frame
  std::size_t stride = 0;              ///< bytes per frame
};

/// readC3d(bytes, size) and, when it succeeds, the layout behind the recording.
ReadOutcome readWithLayout(const std::uint8_t* bytes, std::size_t size, Layout& layout);

}  // namespace c3d
}  // namespace jointfit
