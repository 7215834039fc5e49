// The minimal C3D writer: header (block 1), parameter section (block 2 on), data section, in the
// processor's byte order. A missing sample gets the residual word -1.
#include "readers/c3d/writer.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <string>

#include "readers/c3d/parameters.h"

namespace jointfit {
namespace c3d {

void writeFloatSample(std::uint8_t* dst, const double xyz[3], bool visible, Processor proc) {
  for (int k = 0; k < 3; ++k) writeFloat(dst + 4 * k, visible ? xyz[k] : 0.0, proc);
  writeFloat(dst + 12, visible ? 0.0 : -1.0, proc);
}

void writeIntSample(std::uint8_t* dst, const long counts[3], bool visible, Processor proc) {
  for (int k = 0; k < 3; ++k) writeU16(dst + 2 * k, visible ? static_cast<unsigned>(counts[k]) & 0xffffu : 0u, proc);
  writeU16(dst + 6, visible ? 0u : 0xffffu, proc);
}

namespace {

bool trialIsConsistent(const Trial& t) {
  return t.frames >= 0 && t.markers >= 0 &&
         t.xyz.size() == static_cast<std::size_t>(t.frames) * static_cast<std::size_t>(t.markers) * 3;
}

/// Frame numbers above 65535 as two 16-bit words (low, high), as TRIAL:ACTUAL_*_FIELD holds them.
std::vector<int> lowHigh(long long v) {
  unsigned long long u = static_cast<unsigned long long>(std::max(0LL, v));
  return std::vector<int>{static_cast<int>(u & 0xffff), static_cast<int>((u >> 16) & 0xffff)};
}

/// The POINT, ANALOG and TRIAL groups; the byte of POINT:DATA_START's value goes to dataStartValue.
std::vector<std::uint8_t> parameterRecords(const Trial& trial, Processor proc, const C3dWriteOptions& opt,
                                           int channels, int spf, std::size_t& dataStartValue) {
  const std::size_t frames = static_cast<std::size_t>(trial.frames);
  const std::size_t points = static_cast<std::size_t>(trial.markers);
  ParameterWriter pw(proc);
  pw.group(1, "POINT");
  pw.group(2, "ANALOG");
  pw.group(3, "TRIAL");
  pw.ints(1, "USED", {static_cast<int>(points)}, true);
  pw.floats(1, "SCALE", {opt.floatStorage ? -1.0 : opt.intScale}, true);
  pw.floats(1, "RATE", {trial.rateHz}, true);
  if (frames <= 32767)
    pw.ints(1, "FRAMES", {static_cast<int>(frames)}, true);
  else
    pw.floats(1, "FRAMES", {static_cast<double>(frames)}, true);
  if (frames > 65535) pw.floats(1, "LONG_FRAMES", {static_cast<double>(frames)}, true);
  pw.chars(1, "UNITS", {"mm"}, false);
  for (std::size_t start = 0, k = 1; start < points; start += 255, ++k) {
    std::vector<std::string> rows(trial.labels.begin() + static_cast<long>(start),
                                  trial.labels.begin() + static_cast<long>(std::min(points, start + 255)));
    pw.chars(1, k == 1 ? "LABELS" : "LABELS" + std::to_string(k), rows, true);
  }
  // the value of DATA_START (after name length 1 + id 1 + "DATA_START" 10 + next 2 + type 1 + ndims 1)
  dataStartValue = pw.bytes.size() + 2 + 10 + 2 + 2;
  pw.ints(1, "DATA_START", {0}, true);  // patched by the caller
  pw.ints(2, "USED", {channels}, true);
  pw.floats(2, "RATE", {trial.rateHz * (channels ? spf : 0)}, true);
  const long long firstFrame = trial.firstFrame;
  const long long lastFrame = firstFrame + static_cast<long long>(frames) - 1;
  pw.ints(3, "ACTUAL_START_FIELD", lowHigh(firstFrame), false);
  pw.ints(3, "ACTUAL_END_FIELD", lowHigh(lastFrame), false);
  pw.finish();
  return std::move(pw.bytes);
}

}  // namespace
}  // namespace c3d

std::vector<std::uint8_t> writeC3d(const Trial& trial, const C3dWriteOptions& opt) {
  using namespace c3d;
  std::vector<std::uint8_t> none;
  if (!trialIsConsistent(trial) || trial.markers > 65535 || trial.markers <= 0) return none;
  const Processor proc = (opt.processor == 85 || opt.processor == 86) ? static_cast<Processor>(opt.processor)
                                                                      : Processor::Intel;
  C3dWriteOptions o = opt;
  o.intScale = opt.intScale > 0 ? opt.intScale : 0.1;
  const bool isFloat = o.floatStorage;
  const double intScale = o.intScale;
  const int spf = std::max(1, opt.analogSamplesPerFrame);
  const int channels = std::max(0, opt.analogChannels);
  const std::size_t analogPerFrame = static_cast<std::size_t>(channels) * static_cast<std::size_t>(channels ? spf : 0);
  const std::size_t frames = static_cast<std::size_t>(trial.frames);
  const std::size_t points = static_cast<std::size_t>(trial.markers);
  const std::size_t word = isFloat ? 4 : 2;
  const std::size_t stride = word * (4 * points + analogPerFrame);

  std::size_t dataStartValue = 0;
  std::vector<std::uint8_t> params = parameterRecords(trial, proc, o, channels, spf, dataStartValue);
  const std::size_t paramBlocks = (4 + params.size() + 511) / 512;
  const std::size_t dataBlock = 2 + paramBlocks;  // 1-based
  writeU16(params.data() + dataStartValue, static_cast<unsigned>(std::min<std::size_t>(dataBlock, 65535)), proc);

  std::vector<std::uint8_t> out((dataBlock - 1) * 512 + frames * stride, 0);
  std::uint8_t* b = out.data();
  const long long firstFrame = trial.firstFrame;
  const long long lastFrame = firstFrame + static_cast<long long>(frames) - 1;
  // ---- header ----
  b[0] = 2;
  b[1] = 0x50;
  writeU16(b + 2, static_cast<unsigned>(points), proc);
  writeU16(b + 4, static_cast<unsigned>(analogPerFrame), proc);
  writeU16(b + 6, static_cast<unsigned>(std::min<long long>(std::max(0LL, firstFrame), 65535)), proc);
  writeU16(b + 8, static_cast<unsigned>(std::min<long long>(std::max(0LL, lastFrame), 65535)), proc);
  writeU16(b + 10, 0, proc);
  writeFloat(b + 12, isFloat ? -1.0 : intScale, proc);
  writeU16(b + 16, static_cast<unsigned>(std::min<std::size_t>(dataBlock, 65535)), proc);
  writeU16(b + 18, static_cast<unsigned>(channels ? spf : 0), proc);
  writeFloat(b + 20, trial.rateHz, proc);
  writeU16(b + 298, 0x3039, proc);
  // ---- parameter section ----
  const std::size_t pstart = 512;
  b[pstart] = 1;
  b[pstart + 1] = 0x50;
  b[pstart + 2] = static_cast<std::uint8_t>(std::min<std::size_t>(paramBlocks, 255));
  b[pstart + 3] = static_cast<std::uint8_t>(proc);
  std::memcpy(b + pstart + 4, params.data(), params.size());
  // ---- data (analog samples stay zero) ----
  std::size_t off = (dataBlock - 1) * 512;
  for (std::size_t f = 0; f < frames; ++f) {
    const double* row = trial.xyz.data() + f * points * 3;
    std::uint8_t* q = b + off + f * stride;
    for (std::size_t m = 0; m < points; ++m) {
      const double* p = row + 3 * m;
      const bool visible = std::isfinite(p[0]) && std::isfinite(p[1]) && std::isfinite(p[2]);
      if (isFloat) {
        writeFloatSample(q, p, visible, proc);
        q += 16;
      } else {
        long counts[3];
        for (int k = 0; k < 3; ++k) {
          double c = visible ? std::round(p[k] / intScale) : 0.0;
          counts[k] = static_cast<int>(std::max(-32768.0, std::min(32767.0, c)));
        }
        writeIntSample(q, counts, visible, proc);
        q += 8;
      }
    }
  }
  return out;
}

}  // namespace jointfit
