// Text writers: Trial -> Vicon-style CSV, OpenSim TRC. Markers in mm; a missing sample is an
// empty cell. (The C3D writer is readers/c3d/writer.cpp.)
#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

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

}  // namespace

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

}  // namespace jointfit
