// Writers: Trial -> Vicon-style CSV, OpenSim TRC, minimal C3D. Markers in mm; a missing sample
// is an empty cell (CSV, TRC) or a negative residual word (C3D).
#include <algorithm>
#include <cmath>
#include <cstring>
#include <string>
#include <vector>

#include "readers/c3d_append.h"
#include "readers/reader_util.h"
#include "readers/recording.h"

namespace jointfit {
namespace {

using namespace readers_detail;

/// Appends v with exactly 4 decimals ("%.4f"); fast path for |v| < 1e9, where v x 1e4 is
/// exact to 1e-6 of a unit of the last decimal.
void appendFixed4(std::string& s, double v) {
  if (!(std::fabs(v) < 1e9)) {
    char buf[400];  // "%.4f" of DBL_MAX: sign + 309 digits + '.' + 4 decimals
    int n = std::snprintf(buf, sizeof buf, "%.4f", v);
    if (n > 0) s.append(buf, std::min(static_cast<std::size_t>(n), sizeof buf - 1));
    return;
  }
  long long q = std::llround(v * 10000.0);
  if (q < 0 || (q == 0 && std::signbit(v) && v != 0)) {
    s.push_back('-');
    q = -q;
  }
  char buf[32];
  int n = 0;
  unsigned long long u = static_cast<unsigned long long>(q);
  do {
    buf[n++] = static_cast<char>('0' + u % 10);
    u /= 10;
  } while (u != 0 || n < 5);
  for (int i = n - 1; i >= 4; --i) s.push_back(buf[i]);
  s.push_back('.');
  for (int i = 3; i >= 0; --i) s.push_back(buf[i]);
}

std::string csvQuote(const std::string& label) {
  if (label.find_first_of(",\"\n\r") == std::string::npos) return label;
  std::string q = "\"";
  for (char c : label) {
    if (c == '"') q.push_back('"');
    q.push_back(c == '\n' || c == '\r' ? ' ' : c);
  }
  q.push_back('"');
  return q;
}

std::string noTabs(const std::string& label) {
  std::string s = label;
  for (auto& c : s)
    if (c == '\t' || c == '\n' || c == '\r') c = ' ';
  return s;
}

void appendRow(std::string& out, const Trial& trial, int f, char delim) {
  const double* row = trial.xyz.data() + static_cast<std::size_t>(f) * trial.markers * 3;
  for (int m = 0; m < trial.markers; ++m) {
    const double* p = row + 3 * m;
    bool visible = std::isfinite(p[0]) && std::isfinite(p[1]) && std::isfinite(p[2]);
    for (int k = 0; k < 3; ++k) {
      out.push_back(delim);
      if (visible) appendFixed4(out, p[k]);
    }
  }
  out.push_back('\n');
}

bool trialIsConsistent(const Trial& t) {
  return t.frames >= 0 && t.markers >= 0 &&
         t.xyz.size() == static_cast<std::size_t>(t.frames) * static_cast<std::size_t>(t.markers) * 3;
}

// ---- C3D byte writer ---------------------------------------------------------------------------
class C3dBytes {
 public:
  C3dBytes(std::vector<std::uint8_t>& buf, int proc) : b_(buf), proc_(proc) {}
  void u8(std::size_t off, int v) { b_[off] = static_cast<std::uint8_t>(v); }
  void u16(std::size_t off, unsigned v) {
    if (proc_ == 86) {
      b_[off] = static_cast<std::uint8_t>(v >> 8);
      b_[off + 1] = static_cast<std::uint8_t>(v);
    } else {
      b_[off] = static_cast<std::uint8_t>(v);
      b_[off + 1] = static_cast<std::uint8_t>(v >> 8);
    }
  }
  void f32(std::size_t off, double value) { encodeFloat(b_.data() + off, value, proc_); }
  static void encodeFloat(std::uint8_t* dst, double value, int proc) {
    float f = static_cast<float>(proc == 85 ? value * 4.0 : value);
    std::uint32_t bits;
    std::memcpy(&bits, &f, 4);
    if (proc == 86) {
      dst[0] = static_cast<std::uint8_t>(bits >> 24);
      dst[1] = static_cast<std::uint8_t>(bits >> 16);
      dst[2] = static_cast<std::uint8_t>(bits >> 8);
      dst[3] = static_cast<std::uint8_t>(bits);
    } else if (proc == 84) {
      dst[0] = static_cast<std::uint8_t>(bits);
      dst[1] = static_cast<std::uint8_t>(bits >> 8);
      dst[2] = static_cast<std::uint8_t>(bits >> 16);
      dst[3] = static_cast<std::uint8_t>(bits >> 24);
    } else {  // VAX F-float: IEEE x 4 with the 16-bit words swapped; zero stays zero
      if (f == 0.0f) bits = 0;
      dst[0] = static_cast<std::uint8_t>(bits >> 16);
      dst[1] = static_cast<std::uint8_t>(bits >> 24);
      dst[2] = static_cast<std::uint8_t>(bits);
      dst[3] = static_cast<std::uint8_t>(bits >> 8);
    }
  }

 private:
  std::vector<std::uint8_t>& b_;
  int proc_;
};

/// Parameter-section builder (records in file byte order).
class ParamWriter {
 public:
  explicit ParamWriter(int proc) : proc_(proc) {}
  std::vector<std::uint8_t> bytes;

  void group(int id, const std::string& name) {
    std::size_t start = bytes.size();
    bytes.push_back(static_cast<std::uint8_t>(name.size()));
    bytes.push_back(static_cast<std::uint8_t>(-id));
    bytes.insert(bytes.end(), name.begin(), name.end());
    std::size_t offPos = bytes.size();
    put16(0);
    bytes.push_back(0);  // description length
    patchNext(start, offPos);
  }
  void ints(int group, const std::string& name, const std::vector<int>& values, bool scalar) {
    begin(group, name, 2, scalar ? std::vector<int>{} : std::vector<int>{static_cast<int>(values.size())});
    for (int v : values) put16(static_cast<unsigned>(v) & 0xffff);
    end();
  }
  void floats(int group, const std::string& name, const std::vector<double>& values, bool scalar) {
    begin(group, name, 4, scalar ? std::vector<int>{} : std::vector<int>{static_cast<int>(values.size())});
    for (double v : values) {
      std::uint8_t b[4];
      C3dBytes::encodeFloat(b, v, proc_);
      bytes.insert(bytes.end(), b, b + 4);
    }
    end();
  }
  void chars(int group, const std::string& name, const std::vector<std::string>& rows, bool matrix) {
    std::size_t width = 1;
    for (const auto& r : rows) width = std::max(width, std::min<std::size_t>(r.size(), 255));
    if (!matrix) {
      std::string s = rows.empty() ? std::string() : rows[0].substr(0, 255);
      begin(group, name, -1, {static_cast<int>(s.size())});
      bytes.insert(bytes.end(), s.begin(), s.end());
    } else {
      begin(group, name, -1, {static_cast<int>(width), static_cast<int>(rows.size())});
      for (const auto& r : rows) {
        std::string s = r.substr(0, width);
        s.resize(width, ' ');
        bytes.insert(bytes.end(), s.begin(), s.end());
      }
    }
    end();
  }
  void finish() {
    // last record: next-offset 0 ends the section
    if (lastOffPos_ != std::string::npos) {
      bytes[lastOffPos_] = 0;
      bytes[lastOffPos_ + 1] = 0;
    }
  }

 private:
  int proc_;
  std::size_t curStart_ = 0, curOffPos_ = 0, lastOffPos_ = std::string::npos;

  void put16(unsigned v) {
    if (proc_ == 86) {
      bytes.push_back(static_cast<std::uint8_t>(v >> 8));
      bytes.push_back(static_cast<std::uint8_t>(v));
    } else {
      bytes.push_back(static_cast<std::uint8_t>(v));
      bytes.push_back(static_cast<std::uint8_t>(v >> 8));
    }
  }
  void begin(int group, const std::string& name, int type, const std::vector<int>& dims) {
    curStart_ = bytes.size();
    bytes.push_back(static_cast<std::uint8_t>(name.size()));
    bytes.push_back(static_cast<std::uint8_t>(group));
    bytes.insert(bytes.end(), name.begin(), name.end());
    curOffPos_ = bytes.size();
    put16(0);
    bytes.push_back(static_cast<std::uint8_t>(static_cast<std::int8_t>(type)));
    bytes.push_back(static_cast<std::uint8_t>(dims.size()));
    for (int d : dims) bytes.push_back(static_cast<std::uint8_t>(d));
  }
  void end() {
    bytes.push_back(0);  // description length
    patchNext(curStart_, curOffPos_);
  }
  void patchNext(std::size_t /*start*/, std::size_t offPos) {
    unsigned next = static_cast<unsigned>(bytes.size() - offPos);
    if (proc_ == 86) {
      bytes[offPos] = static_cast<std::uint8_t>(next >> 8);
      bytes[offPos + 1] = static_cast<std::uint8_t>(next);
    } else {
      bytes[offPos] = static_cast<std::uint8_t>(next);
      bytes[offPos + 1] = static_cast<std::uint8_t>(next >> 8);
    }
    lastOffPos_ = offPos;
  }
};

}  // namespace

void encodeC3dFloat(std::uint8_t* dst, double value, int processor) { C3dBytes::encodeFloat(dst, value, processor); }

std::string writeCsv(const Trial& trial) {
  if (!trialIsConsistent(trial)) return std::string();
  std::string out;
  out.reserve(64 + static_cast<std::size_t>(trial.frames) * (static_cast<std::size_t>(trial.markers) * 30 + 12));
  out += "Trajectories\n";
  out += format("%.17g\n", trial.rateHz);
  out += ",";
  for (int m = 0; m < trial.markers; ++m) out += "," + csvQuote(trial.labels[m]) + ",,";
  out += "\nFrame,Sub Frame";
  for (int m = 0; m < trial.markers; ++m) out += ",X,Y,Z";
  out += "\n,";
  for (int m = 0; m < trial.markers; ++m) out += ",mm,mm,mm";
  out += "\n";
  for (int f = 0; f < trial.frames; ++f) {
    out += std::to_string(static_cast<long long>(trial.firstFrame) + f);
    out += ",0";
    appendRow(out, trial, f, ',');
  }
  return out;
}

std::string writeTrc(const Trial& trial) {
  if (!trialIsConsistent(trial)) return std::string();
  std::string out;
  out.reserve(256 + static_cast<std::size_t>(trial.frames) * (static_cast<std::size_t>(trial.markers) * 30 + 24));
  out += "PathFileType\t4\t(X/Y/Z)\tjointfit.trc\n";
  out += "DataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits\tOrigDataRate\tOrigDataStartFrame\tOrigNumFrames\n";
  out += format("%.17g\t%.17g\t%d\t%d\tmm\t%.17g\t%d\t%d\n", trial.rateHz, trial.rateHz, trial.frames, trial.markers,
                trial.rateHz, trial.firstFrame, trial.frames);
  out += "Frame#\tTime";
  for (int m = 0; m < trial.markers; ++m) out += "\t" + noTabs(trial.labels[m]) + "\t\t";
  out += "\n\t";
  for (int m = 0; m < trial.markers; ++m) out += format("\tX%d\tY%d\tZ%d", m + 1, m + 1, m + 1);
  out += "\n\n";
  for (int f = 0; f < trial.frames; ++f) {
    out += std::to_string(static_cast<long long>(trial.firstFrame) + f);
    out.push_back('\t');
    double t = trial.rateHz > 0 ? f / trial.rateHz : 0.0;
    out += format("%.6f", t);
    appendRow(out, trial, f, '\t');
  }
  return out;
}

std::vector<std::uint8_t> writeC3d(const Trial& trial, const C3dWriteOptions& opt) {
  std::vector<std::uint8_t> none;
  if (!trialIsConsistent(trial) || trial.markers > 65535 || trial.markers <= 0) return none;
  const int proc = (opt.processor == 85 || opt.processor == 86) ? opt.processor : 84;
  const bool isFloat = opt.floatStorage;
  const double intScale = opt.intScale > 0 ? opt.intScale : 0.1;
  const int spf = std::max(1, opt.analogSamplesPerFrame);
  const int channels = std::max(0, opt.analogChannels);
  const std::size_t analogPerFrame = static_cast<std::size_t>(channels) * static_cast<std::size_t>(channels ? spf : 0);
  const std::size_t frames = static_cast<std::size_t>(trial.frames);
  const std::size_t points = static_cast<std::size_t>(trial.markers);
  const std::size_t word = isFloat ? 4 : 2;
  const std::size_t stride = word * (4 * points + analogPerFrame);

  // ---- parameters ----
  ParamWriter pw(proc);
  pw.group(1, "POINT");
  pw.group(2, "ANALOG");
  pw.group(3, "TRIAL");
  pw.ints(1, "USED", {static_cast<int>(points)}, true);
  pw.floats(1, "SCALE", {isFloat ? -1.0 : intScale}, true);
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
  std::size_t dataStartPatch = pw.bytes.size();
  pw.ints(1, "DATA_START", {0}, true);  // patched below
  pw.ints(2, "USED", {channels}, true);
  pw.floats(2, "RATE", {trial.rateHz * (channels ? spf : 0)}, true);
  long long firstFrame = trial.firstFrame;
  long long lastFrame = firstFrame + static_cast<long long>(frames) - 1;
  auto lowHigh = [](long long v) {
    unsigned long long u = static_cast<unsigned long long>(std::max(0LL, v));
    return std::vector<int>{static_cast<int>(u & 0xffff), static_cast<int>((u >> 16) & 0xffff)};
  };
  pw.ints(3, "ACTUAL_START_FIELD", lowHigh(firstFrame), false);
  pw.ints(3, "ACTUAL_END_FIELD", lowHigh(lastFrame), false);
  pw.finish();
  const std::size_t paramBlocks = (4 + pw.bytes.size() + 511) / 512;
  const std::size_t dataBlock = 2 + paramBlocks;  // 1-based
  // patch DATA_START value (offset: name len 1 + id 1 + "DATA_START" 10 + next 2 + type 1 + ndims 1)
  {
    std::size_t valueOff = dataStartPatch + 2 + 10 + 2 + 2;
    unsigned v = static_cast<unsigned>(std::min<std::size_t>(dataBlock, 65535));
    if (proc == 86) {
      pw.bytes[valueOff] = static_cast<std::uint8_t>(v >> 8);
      pw.bytes[valueOff + 1] = static_cast<std::uint8_t>(v);
    } else {
      pw.bytes[valueOff] = static_cast<std::uint8_t>(v);
      pw.bytes[valueOff + 1] = static_cast<std::uint8_t>(v >> 8);
    }
  }

  std::vector<std::uint8_t> out((dataBlock - 1) * 512 + frames * stride, 0);
  C3dBytes w(out, proc);
  // ---- header ----
  w.u8(0, 2);
  w.u8(1, 0x50);
  w.u16(2, static_cast<unsigned>(points));
  w.u16(4, static_cast<unsigned>(analogPerFrame));
  w.u16(6, static_cast<unsigned>(std::min<long long>(std::max(0LL, firstFrame), 65535)));
  w.u16(8, static_cast<unsigned>(std::min<long long>(std::max(0LL, lastFrame), 65535)));
  w.u16(10, 0);
  w.f32(12, isFloat ? -1.0 : intScale);
  w.u16(16, static_cast<unsigned>(std::min<std::size_t>(dataBlock, 65535)));
  w.u16(18, static_cast<unsigned>(channels ? spf : 0));
  w.f32(20, trial.rateHz);
  w.u16(298, 0x3039);
  // ---- parameter section ----
  const std::size_t pstart = 512;
  w.u8(pstart, 1);
  w.u8(pstart + 1, 0x50);
  w.u8(pstart + 2, static_cast<int>(std::min<std::size_t>(paramBlocks, 255)));
  w.u8(pstart + 3, proc);
  std::memcpy(out.data() + pstart + 4, pw.bytes.data(), pw.bytes.size());
  // ---- data ----
  std::size_t off = (dataBlock - 1) * 512;
  for (std::size_t f = 0; f < frames; ++f) {
    const double* row = trial.xyz.data() + f * points * 3;
    std::size_t o = off + f * stride;
    for (std::size_t m = 0; m < points; ++m) {
      const double* p = row + 3 * m;
      bool visible = std::isfinite(p[0]) && std::isfinite(p[1]) && std::isfinite(p[2]);
      if (isFloat) {
        for (int k = 0; k < 3; ++k) w.f32(o + 4 * k, visible ? p[k] : 0.0);
        w.f32(o + 12, visible ? 0.0 : -1.0);
        o += 16;
      } else {
        for (int k = 0; k < 3; ++k) {
          double q = visible ? std::round(p[k] / intScale) : 0.0;
          q = std::max(-32768.0, std::min(32767.0, q));
          w.u16(o + 2 * k, static_cast<unsigned>(static_cast<int>(q)) & 0xffff);
        }
        w.u16(o + 6, visible ? 0u : 0xffffu);
        o += 8;
      }
    }
    // analog samples stay zero
  }
  return out;
}

}  // namespace jointfit
