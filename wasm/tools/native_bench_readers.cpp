// Reader benchmark (native): generates in memory a large float/Intel C3D (>= 100 000 frames,
// >= 200 MB) with writeC3d and the equivalent Vicon-style CSV with writeCsv, then times
// readC3d and readText (median of 3 runs each) and prints one JSON line per measurement:
//   {"bench":"read-c3d","impl":"native","bytes":N,"frames":F,"median_s":t,"mb_per_s":x,"peak_rss_mb":m}
// mb_per_s is input megabytes (1e6 bytes) per second. peak_rss_mb is the process's peak resident
// set during the parses (Linux VmHWM, reset before each measurement via /proc/self/clear_refs;
// it includes the input buffer held in memory). The "-warm" lines repeat the measurements with
// freed memory kept in the heap, so that kernel page faults on fresh output memory are excluded.
//   jointfit_native_bench_readers [--frames N] [--points P]
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#ifdef __GLIBC__
#include <malloc.h>
#endif
#include <string>
#include <vector>

#include "readers/recording.h"

using namespace jointfit;

namespace {

double peakRssMb() {
  std::ifstream in("/proc/self/status");
  std::string line;
  while (std::getline(in, line))
    if (line.rfind("VmHWM:", 0) == 0) return std::atof(line.c_str() + 6) / 1024.0;
  return 0;
}

void resetPeakRss() {
  std::ofstream out("/proc/self/clear_refs");
  if (out) out << "5";
}

// A trial of `frames` x `points` at 200 Hz, its samples zero, its labels `label(m)`.
template <class Label>
Trial sizedTrial(int frames, int points, Label label) {
  Trial t;
  t.frames = frames;
  t.markers = points;
  t.rateHz = 200;
  t.firstFrame = 1;
  for (int m = 0; m < points; ++m) t.labels.push_back(label(m));
  t.xyz.resize(static_cast<std::size_t>(frames) * points * 3);
  return t;
}

Trial makeTrial(int frames, int points) {
  Trial t = sizedTrial(frames, points, [](int m) { return "Subject:M" + std::to_string(m + 1); });
  std::uint64_t s = 0x9e3779b97f4a7c15ull;
  for (int f = 0; f < frames; ++f)
    for (int m = 0; m < points; ++m) {
      double* p = &t.xyz[(static_cast<std::size_t>(f) * points + m) * 3];
      s ^= s << 13;
      s ^= s >> 7;
      s ^= s << 17;
      if (s % 50 == 0) {  // 2 % gaps
        p[0] = p[1] = p[2] = NAN;
        continue;
      }
      double phase = 0.01 * f + 0.1 * m;
      p[0] = 1000.0 * std::sin(phase) + m;
      p[1] = 800.0 * std::cos(phase) - m;
      p[2] = 900.0 + 100.0 * std::sin(2 * phase);
    }
  return t;
}

/// A trial with joints for the page benchmark (tests/bench/browser_app_bench.mjs): a chain of
/// rigid segments of 10 markers each (130 markers: 13 segments), every segment hinged to the
/// previous one at its distal end and swinging about its own axis with its own period, the first
/// one translating and turning slowly; 0.3 mm of uniform noise on every coordinate, no gaps. The
/// cluster search finds the segments and a joint between two of them, as on a full-body trial.
Trial makeJointTrial(int frames, int points) {
  Trial t = sizedTrial(frames, points, [](int m) {
    return "Subject:S" + std::to_string(m / 10 + 1) + "M" + std::to_string(m % 10 + 1);
  });
  const int segments = (points + 9) / 10;
  std::uint64_t s = 0x2545f4914f6cdd1dull;
  auto uniform = [&s] {  // [-0.5, 0.5)
    s ^= s << 13;
    s ^= s >> 7;
    s ^= s << 17;
    return static_cast<double>(s >> 11) / 9007199254740992.0 - 0.5;
  };
  // marker positions in their segment's frame: a spread-out cluster around the segment's middle
  std::vector<double> local(static_cast<std::size_t>(points) * 3);
  for (auto& v : local) v = 120.0 * uniform();
  const double length = 400.0;  // mm, hinge to hinge along the segment's -z
  for (int f = 0; f < frames; ++f) {
    const double time = f / t.rateHz;
    // segment frame: rotation R (row-major) and origin o (its proximal hinge)
    double R[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
    double o[3] = {200.0 * std::sin(0.05 * time), 100.0 * std::cos(0.03 * time), 1000.0};
    const double yaw = 0.5 * std::sin(0.1 * time);
    const double c0 = std::cos(yaw), s0 = std::sin(yaw);
    double Rz[9] = {c0, -s0, 0, s0, c0, 0, 0, 0, 1};
    std::copy(Rz, Rz + 9, R);
    for (int k = 0; k < segments; ++k) {
      if (k > 0) {
        // hinge at the previous segment's distal end, about its local x (even k) or y (odd k)
        double end[3] = {R[2] * -length, R[5] * -length, R[8] * -length};
        for (int a = 0; a < 3; ++a) o[a] += end[a];
        const double angle = 0.6 * std::sin(2 * 3.141592653589793 * (0.2 + 0.07 * k) * time + k);
        const double c = std::cos(angle), sn = std::sin(angle);
        const double H[9] = {1, 0, 0, 0, c, -sn, 0, sn, c};
        const double G[9] = {c, 0, sn, 0, 1, 0, -sn, 0, c};
        const double* J = k % 2 ? G : H;
        double N[9];
        for (int i = 0; i < 3; ++i)
          for (int j = 0; j < 3; ++j) N[i * 3 + j] = R[i * 3] * J[j] + R[i * 3 + 1] * J[3 + j] + R[i * 3 + 2] * J[6 + j];
        std::copy(N, N + 9, R);
      }
      for (int m = k * 10; m < std::min(points, k * 10 + 10); ++m) {
        const double* l = &local[static_cast<std::size_t>(m) * 3];
        const double q[3] = {l[0], l[1], l[2] - 0.5 * length};
        double* p = &t.xyz[(static_cast<std::size_t>(f) * points + m) * 3];
        for (int a = 0; a < 3; ++a) p[a] = o[a] + R[a * 3] * q[0] + R[a * 3 + 1] * q[1] + R[a * 3 + 2] * q[2] + 0.3 * uniform();
      }
    }
  }
  return t;
}

template <class F>
void bench(const std::string& name, std::size_t bytes, F&& parse) {
  std::vector<double> times;
  double peak = 0;
  int frames = 0;
  for (int run = 0; run < 3; ++run) {
    resetPeakRss();
    auto t0 = std::chrono::steady_clock::now();
    ReadOutcome r = parse();
    double dt = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    peak = std::max(peak, peakRssMb());
    if (!r.ok) {
      std::fprintf(stderr, "%s failed: %s %s\n", name.c_str(), r.error.code.c_str(), r.error.message.c_str());
      std::exit(1);
    }
    frames = r.recording.trial.frames;
    times.push_back(dt);
  }
  std::sort(times.begin(), times.end());
  double med = times[1];
  std::printf("{\"bench\":\"%s\",\"impl\":\"native\",\"bytes\":%zu,\"frames\":%d,\"median_s\":%.4f,"
              "\"mb_per_s\":%.1f,\"peak_rss_mb\":%.0f}\n",
              name.c_str(), bytes, frames, med, static_cast<double>(bytes) / 1e6 / med, peak);
  std::fflush(stdout);
}

}  // namespace

int main(int argc, char** argv) {
  int frames = 100000, points = 130;  // 100 000 x 130 x 16 bytes = 208 MB of point data
  const char* writeDir = nullptr;      // --write DIR: also save the two files (for the wasm bench)
  const char* writeJoint = nullptr;    // --write-joint FILE: save makeJointTrial as a C3D (the page bench)
  for (int i = 1; i + 1 < argc; i += 2) {
    if (!std::strcmp(argv[i], "--frames")) frames = std::atoi(argv[i + 1]);
    if (!std::strcmp(argv[i], "--points")) points = std::atoi(argv[i + 1]);
    if (!std::strcmp(argv[i], "--write")) writeDir = argv[i + 1];
    if (!std::strcmp(argv[i], "--write-joint")) writeJoint = argv[i + 1];
  }
  if (writeJoint) {
    const std::vector<std::uint8_t> c3d = writeC3d(makeJointTrial(frames, points));
    std::FILE* f = std::fopen(writeJoint, "wb");
    if (!f) return 1;
    const bool ok = std::fwrite(c3d.data(), 1, c3d.size(), f) == c3d.size();
    return std::fclose(f) == 0 && ok ? 0 : 1;
  }
  if (writeDir) {
    const std::vector<std::uint8_t> c3d = writeC3d(makeTrial(frames, points));
    const std::string csv = writeCsv(makeTrial(frames, points));
    std::FILE* f = std::fopen((std::string(writeDir) + "/bench.c3d").c_str(), "wb");
    if (!f) return 1;
    std::fwrite(c3d.data(), 1, c3d.size(), f);
    std::fclose(f);
    f = std::fopen((std::string(writeDir) + "/bench.csv").c_str(), "wb");
    if (!f) return 1;
    std::fwrite(csv.data(), 1, csv.size(), f);
    std::fclose(f);
    return 0;
  }
  auto makeC3d = [&] { return writeC3d(makeTrial(frames, points)); };
  auto makeCsv = [&] { return writeCsv(makeTrial(frames, points)); };
  // "cold": every run gets fresh pages from the kernel for its output (glibc mmaps and unmaps
  // blocks this large), as a one-off read does. Page faults dominate on this VM: touching
  // 400 MB of fresh memory takes ~2 s here, against ~0.03 s to rewrite it. Only the input of
  // the measurement is held while it runs.
  {
    auto c3d = makeC3d();
    bench("read-c3d", c3d.size(), [&] { return readC3d(c3d.data(), c3d.size()); });
  }
  {
    auto csv = makeCsv();
    bench("read-csv", csv.size(), [&] { return readText(csv.data(), csv.size(), "bench.csv"); });
  }
#ifdef __GLIBC__
  // "warm": keep freed memory in the heap so runs 2 and 3 reuse the pages of run 1 (as a
  // long-lived process or an already grown wasm heap does): the parsing cost alone.
  mallopt(M_MMAP_THRESHOLD, 1 << 30);
  mallopt(M_TRIM_THRESHOLD, 1 << 30);
  mallopt(M_MMAP_MAX, 0);
  {
    auto c3d = makeC3d();
    bench("read-c3d-warm", c3d.size(), [&] { return readC3d(c3d.data(), c3d.size()); });
  }
  {
    auto csv = makeCsv();
    bench("read-csv-warm", csv.size(), [&] { return readText(csv.data(), csv.size(), "bench.csv"); });
  }
#endif
  return 0;
}
