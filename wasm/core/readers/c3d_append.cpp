// Appending points to a C3D file (c3d.org "The C3D File Format User Guide", 2008: header
// words, parameter records, frame layout). The file is first read by this project's reader, so
// the frame count, units and storage agree with what every other part of jointfit sees; then the
// parameter section is re-linked record by record and the data section re-strided.
#include "readers/c3d_append.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <string>
#include <vector>

#include "readers/reader_util.h"
#include "readers/recording.h"

namespace jointfit {
namespace {

using namespace readers_detail;

constexpr std::size_t kBlock = 512;
constexpr std::size_t kRowsPerLabelParam = 255;  // a char matrix dimension is one byte

C3dAppendOutcome failure(const char* code, std::string message) {
  C3dAppendOutcome o;
  o.code = code;
  o.message = std::move(message);
  return o;
}

struct Endian {
  int proc = 84;
  unsigned u16(const std::uint8_t* p) const { return proc == 86 ? (p[0] << 8) | p[1] : p[0] | (p[1] << 8); }
  void put16(std::vector<std::uint8_t>& b, unsigned v) const {
    if (proc == 86) {
      b.push_back(static_cast<std::uint8_t>(v >> 8));
      b.push_back(static_cast<std::uint8_t>(v));
    } else {
      b.push_back(static_cast<std::uint8_t>(v));
      b.push_back(static_cast<std::uint8_t>(v >> 8));
    }
  }
  void set16(std::uint8_t* p, unsigned v) const {
    if (proc == 86) {
      p[0] = static_cast<std::uint8_t>(v >> 8);
      p[1] = static_cast<std::uint8_t>(v);
    } else {
      p[0] = static_cast<std::uint8_t>(v);
      p[1] = static_cast<std::uint8_t>(v >> 8);
    }
  }
};

/// One parameter-section record as stored: the name-length byte (its sign is the lock flag),
/// the id byte (negative: a group), the name, and everything after the next-offset word.
struct Record {
  std::int8_t nameLen = 0;
  std::int8_t id = 0;
  std::string name;
  std::vector<std::uint8_t> body;
  bool isGroup() const { return id < 0; }
};

/// Length of a record's body from its structure (for the last record, whose offset may be 0).
std::size_t structuralBodyLength(const std::uint8_t* p, std::size_t avail, bool group) {
  std::size_t i = 0;
  if (!group) {
    if (avail < 2) return 0;
    const int type = static_cast<std::int8_t>(p[0]);
    const int nd = p[1];
    i = 2;
    if (i + static_cast<std::size_t>(nd) > avail) return 0;
    std::size_t n = 1;
    for (int d = 0; d < nd; ++d) n *= p[i + static_cast<std::size_t>(d)];
    i += static_cast<std::size_t>(nd) + n * static_cast<std::size_t>(std::abs(type));
  }
  if (i >= avail) return 0;
  i += 1 + p[i];  // description
  return i <= avail ? i : 0;
}

/// A parameter's body: type, dims, data, then the description bytes kept from `descFrom`.
std::vector<std::uint8_t> paramBody(int type, const std::vector<int>& dims, const std::vector<std::uint8_t>& data,
                                    const std::vector<std::uint8_t>& descFrom) {
  std::vector<std::uint8_t> b;
  b.push_back(static_cast<std::uint8_t>(static_cast<std::int8_t>(type)));
  b.push_back(static_cast<std::uint8_t>(dims.size()));
  for (int d : dims) b.push_back(static_cast<std::uint8_t>(d));
  b.insert(b.end(), data.begin(), data.end());
  // The description sits after the data of the record it is taken from.
  std::vector<std::uint8_t> desc{0};
  if (!descFrom.empty()) {
    const int nd = descFrom[1];
    std::size_t n = 1;
    for (int d = 0; d < nd; ++d) n *= descFrom[2 + static_cast<std::size_t>(d)];
    std::size_t at = 2 + static_cast<std::size_t>(nd) + n * static_cast<std::size_t>(std::abs(static_cast<std::int8_t>(descFrom[0])));
    if (at < descFrom.size() && at + 1 + descFrom[at] <= descFrom.size())
      desc.assign(descFrom.begin() + static_cast<long>(at), descFrom.begin() + static_cast<long>(at + 1 + descFrom[at]));
  }
  b.insert(b.end(), desc.begin(), desc.end());
  return b;
}

/// Rows of a char parameter (a matrix [width, rows] or one string).
std::vector<std::string> charRows(const std::vector<std::uint8_t>& body) {
  std::vector<std::string> rows;
  if (body.size() < 2 || static_cast<std::int8_t>(body[0]) != -1) return rows;
  const int nd = body[1];
  if (body.size() < 2 + static_cast<std::size_t>(nd)) return rows;
  const std::uint8_t* data = body.data() + 2 + nd;
  const std::size_t avail = body.size() - 2 - static_cast<std::size_t>(nd);
  if (nd == 0) return rows;
  const std::size_t width = body[2];
  std::size_t count = 1;
  for (int d = 1; d < nd; ++d) count *= body[2 + static_cast<std::size_t>(d)];
  for (std::size_t r = 0; r < count && (r + 1) * width <= avail; ++r)
    rows.emplace_back(reinterpret_cast<const char*>(data + r * width), width);
  return rows;
}

std::vector<std::uint8_t> charMatrixData(const std::vector<std::string>& rows, std::size_t width) {
  std::vector<std::uint8_t> d;
  d.reserve(rows.size() * width);
  for (const auto& r : rows) {
    std::string s = r.substr(0, width);
    s.resize(width, ' ');
    d.insert(d.end(), s.begin(), s.end());
  }
  return d;
}

/// "LABELS" -> 1, "LABELS2" -> 2, ...; 0 when `name` is not base or base + a number >= 2.
int seriesIndex(const std::string& name, const char* base) {
  const std::size_t n = std::strlen(base);
  if (name.size() < n || !iequals(std::string_view(name).substr(0, n), base)) return 0;
  if (name.size() == n) return 1;
  int k = 0;
  for (std::size_t i = n; i < name.size(); ++i) {
    if (name[i] < '0' || name[i] > '9') return 0;
    k = 10 * k + (name[i] - '0');
    if (k > 1000) return 0;
  }
  return k >= 2 ? k : 0;
}

}  // namespace

C3dAppendOutcome appendC3dPoints(const std::uint8_t* bytes, std::size_t size, const AddedPoints& added) {
  if (!bytes || size < kBlock + 4) return failure("not-c3d", "the file is too short to be a C3D file");
  const ReadOutcome read = readC3d(bytes, size);
  if (!read.ok) return failure(read.error.code.c_str(), read.error.message);
  const Trial& trial = read.recording.trial;
  const std::size_t N = added.labels.size();
  if (N == 0) return failure("invalid-input", "no points to add");
  if (added.frames != trial.frames || added.xyz.size() != static_cast<std::size_t>(trial.frames) * N * 3)
    return failure("invalid-input", format("the added points have %d frames (%zu values) but the file has %d frames",
                                           added.frames, added.xyz.size(), trial.frames));
  if (!added.descriptions.empty() && added.descriptions.size() != N)
    return failure("invalid-input", "give one description per added point (or none)");
  for (std::size_t i = 0; i < N; ++i) {
    const std::string& l = added.labels[i];
    if (l.empty() || l.size() > 255 || cleanText(l) != l)
      return failure("invalid-input", format("added point %zu: the label '%s' must be 1-255 printable characters without leading or trailing blanks", i + 1, l.c_str()));
    if (trial.find(l) >= 0) return failure("invalid-input", format("the file already has a point labelled %s", l.c_str()));
    for (std::size_t j = 0; j < i; ++j)
      if (added.labels[j] == l) return failure("invalid-input", format("the added label %s appears twice", l.c_str()));
  }

  // ---- header and parameter section -----------------------------------------------------
  const std::size_t paramBlock = bytes[0];
  const std::size_t pstart = paramBlock >= 1 ? (paramBlock - 1) * kBlock : 0;
  if (paramBlock < 2 || pstart + 4 > size)
    return failure("unsupported", format("the parameter section starts at block %zu; only files with the header in block 1 and the parameters after it can be rewritten", paramBlock));
  Endian e;
  e.proc = bytes[pstart + 3];
  if (e.proc < 84 || e.proc > 86) return failure("not-c3d", format("unknown processor type %d", e.proc));
  const std::size_t hdrPoints = e.u16(bytes + 2);
  const std::size_t analogPerFrame = e.u16(bytes + 4);
  const std::size_t dataBlock = e.u16(bytes + 16);
  // A C3D float as the reader decodes it (VAX F-float: IEEE bits with swapped words, / 4).
  auto decodeFloat = [&](const std::uint8_t* q) {
    std::uint32_t bits;
    if (e.proc == 86) bits = (std::uint32_t(q[0]) << 24) | (std::uint32_t(q[1]) << 16) | (std::uint32_t(q[2]) << 8) | q[3];
    else if (e.proc == 84) bits = std::uint32_t(q[0]) | (std::uint32_t(q[1]) << 8) | (std::uint32_t(q[2]) << 16) | (std::uint32_t(q[3]) << 24);
    else bits = std::uint32_t(q[2]) | (std::uint32_t(q[3]) << 8) | (std::uint32_t(q[0]) << 16) | (std::uint32_t(q[1]) << 24);
    float f;
    std::memcpy(&f, &bits, 4);
    return e.proc == 85 ? static_cast<double>(f) / 4.0 : static_cast<double>(f);
  };
  const std::size_t pEnd = std::min(size, dataBlock >= 2 ? (dataBlock - 1) * kBlock : size);
  std::vector<Record> records;
  {
    std::size_t i = pstart + 4;
    while (i + 2 <= pEnd) {
      const std::int8_t nl = static_cast<std::int8_t>(bytes[i]);
      if (nl == 0) break;
      const std::size_t len = static_cast<std::size_t>(std::abs(nl));
      if (i + 2 + len + 2 > pEnd) break;
      Record r;
      r.nameLen = nl;
      r.id = static_cast<std::int8_t>(bytes[i + 1]);
      r.name.assign(reinterpret_cast<const char*>(bytes + i + 2), len);
      const std::size_t offPos = i + 2 + len;
      unsigned next = e.u16(bytes + offPos);
      // A next-offset past the section ends the walk (as in the reader; sgi_int.c3d's last
      // record, LABELS, points 16 kB ahead): that record's length comes from its structure.
      if (next >= 2 && offPos + next > pEnd) next = 0;
      std::size_t bodyLen = next >= 2 ? next - 2 : structuralBodyLength(bytes + offPos + 2, pEnd - offPos - 2, r.isGroup());
      if (bodyLen == 0 || offPos + 2 + bodyLen > pEnd) break;
      r.body.assign(bytes + offPos + 2, bytes + offPos + 2 + bodyLen);
      records.push_back(std::move(r));
      if (next < 2) break;
      i = offPos + next;
    }
  }
  int pointGroup = 0;
  for (const auto& r : records)
    if (r.isGroup() && iequals(r.name, "POINT")) pointGroup = -r.id;
  if (pointGroup == 0) return failure("unsupported", "the file has no POINT group to add points to");

  // The points the data section holds per frame, as the reader used them.
  const std::size_t P = static_cast<std::size_t>(trial.markers + read.recording.modelOutputs.markers);
  double paramScale = 0;
  for (const auto& r : records) {
    if (r.isGroup() || r.id != pointGroup) continue;
    if (iequals(r.name, "USED") && r.body.size() >= 4 && r.body[1] == 0 && static_cast<std::int8_t>(r.body[0]) == 2 &&
        e.u16(r.body.data() + 2) != P)
      return failure("unsupported", format("POINT:USED (%u) disagrees with the %zu points read; this file cannot be rewritten safely",
                                           e.u16(r.body.data() + 2), P));
    if (iequals(r.name, "SCALE") && r.body.size() >= 2 && static_cast<std::int8_t>(r.body[0]) == 4 &&
        r.body.size() >= 2 + static_cast<std::size_t>(r.body[1]) + 4)
      paramScale = decodeFloat(r.body.data() + 2 + r.body[1]);
  }
  if (hdrPoints != P) return failure("unsupported", format("the header says %zu points but %zu were read; this file cannot be rewritten safely", hdrPoints, P));
  // Storage as the reader decides it: the header scale, else POINT:SCALE; negative = float.
  double scale = decodeFloat(bytes + 12);
  if (!std::isfinite(scale) || scale == 0) scale = paramScale != 0 && std::isfinite(paramScale) ? paramScale : -1.0;
  const bool floatStorage = scale < 0;
  scale = std::fabs(scale);
  const double mmPerUnit = read.recording.sourceUnits.empty() || unitFactor(read.recording.sourceUnits) <= 0
                               ? 1.0 : unitFactor(read.recording.sourceUnits);

  // ---- the new parameter records ----------------------------------------------------------
  // Labels and descriptions of the file's points, then the added ones.
  auto collect = [&](const char* base, std::vector<std::string>& rows, std::size_t& width, std::vector<std::uint8_t>& firstBody) {
    std::vector<std::pair<int, const Record*>> parts;
    for (const auto& r : records)
      if (!r.isGroup() && r.id == pointGroup) {
        int k = seriesIndex(r.name, base);
        if (k) parts.emplace_back(k, &r);
      }
    std::sort(parts.begin(), parts.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
    for (const auto& [k, r] : parts) {
      if (k == 1) firstBody = r->body;
      const auto rr = charRows(r->body);
      if (!rr.empty()) width = std::max(width, rr[0].size());
      rows.insert(rows.end(), rr.begin(), rr.end());
    }
    return !parts.empty();
  };
  std::vector<std::string> labelRows, descRows;
  std::size_t labelWidth = 1, descWidth = 1;
  std::vector<std::uint8_t> labelBody, descBody;
  const bool hasLabels = collect("LABELS", labelRows, labelWidth, labelBody);
  const bool hasDesc = collect("DESCRIPTIONS", descRows, descWidth, descBody);
  if (!hasLabels) {
    // No LABELS parameter: the reader names the points M001... after their position; writing those
    // names keeps the labels every reader sees the same once LABELS exists for the added points.
    for (std::size_t i = 0; i < P; ++i) labelRows.push_back(format("M%03zu", i + 1));
    labelWidth = std::max<std::size_t>(labelWidth, 4);
  }
  labelRows.resize(P, std::string());
  for (const auto& l : added.labels) {
    labelRows.push_back(l);
    labelWidth = std::max(labelWidth, l.size());
  }
  if (hasDesc) {
    descRows.resize(P, std::string());
    for (std::size_t i = 0; i < N; ++i) {
      std::string d = added.descriptions.empty() ? std::string() : added.descriptions[i].substr(0, 255);
      descRows.push_back(d);
      descWidth = std::max(descWidth, d.size());
    }
  }
  auto series = [&](const char* base, const std::vector<std::string>& rows, std::size_t width, const std::vector<std::uint8_t>& descFrom) {
    std::vector<Record> out;
    for (std::size_t start = 0, k = 1; start < rows.size(); start += kRowsPerLabelParam, ++k) {
      std::vector<std::string> part(rows.begin() + static_cast<long>(start),
                                    rows.begin() + static_cast<long>(std::min(rows.size(), start + kRowsPerLabelParam)));
      Record r;
      r.name = k == 1 ? std::string(base) : std::string(base) + std::to_string(k);
      r.nameLen = static_cast<std::int8_t>(r.name.size());
      r.id = static_cast<std::int8_t>(pointGroup);
      r.body = paramBody(-1, {static_cast<int>(width), static_cast<int>(part.size())}, charMatrixData(part, width),
                         k == 1 ? descFrom : std::vector<std::uint8_t>{});
      out.push_back(std::move(r));
    }
    return out;
  };
  const std::vector<Record> newLabels = series("LABELS", labelRows, labelWidth, labelBody);
  const std::vector<Record> newDescs = hasDesc ? series("DESCRIPTIONS", descRows, descWidth, descBody) : std::vector<Record>{};

  const std::size_t total = P + N;
  if (total > 32767) return failure("unsupported", format("%zu points do not fit POINT:USED", total));
  std::vector<Record> out;
  bool labelsPlaced = false, descsPlaced = false;
  std::size_t dataStartValue = std::string::npos;  // index into out of POINT:DATA_START
  for (const auto& r : records) {
    if (!r.isGroup() && r.id == pointGroup) {
      if (seriesIndex(r.name, "LABELS")) {
        if (!labelsPlaced) out.insert(out.end(), newLabels.begin(), newLabels.end());
        labelsPlaced = true;
        continue;
      }
      if (hasDesc && seriesIndex(r.name, "DESCRIPTIONS")) {
        if (!descsPlaced) out.insert(out.end(), newDescs.begin(), newDescs.end());
        descsPlaced = true;
        continue;
      }
      if (iequals(r.name, "USED")) {
        Record u = r;
        std::vector<std::uint8_t> v;
        e.put16(v, static_cast<unsigned>(total));
        u.body = paramBody(2, {}, v, r.body);
        out.push_back(std::move(u));
        continue;
      }
      if (iequals(r.name, "DATA_START")) dataStartValue = out.size();
    }
    out.push_back(r);
  }
  if (!labelsPlaced) out.insert(out.end(), newLabels.begin(), newLabels.end());

  // Serialise: each record's next-offset points at the following record; the last is 0.
  auto serialise = [&](std::vector<std::uint8_t>& s) {
    s.clear();
    for (std::size_t k = 0; k < out.size(); ++k) {
      const Record& r = out[k];
      s.push_back(static_cast<std::uint8_t>(r.nameLen));
      s.push_back(static_cast<std::uint8_t>(r.id));
      s.insert(s.end(), r.name.begin(), r.name.end());
      e.put16(s, k + 1 < out.size() ? static_cast<unsigned>(r.body.size() + 2) : 0u);
      s.insert(s.end(), r.body.begin(), r.body.end());
    }
  };
  std::vector<std::uint8_t> section;
  serialise(section);
  const std::size_t paramBlocks = (4 + section.size() + kBlock - 1) / kBlock;
  const std::size_t newDataBlock = paramBlock + paramBlocks;
  if (paramBlocks > 255 || newDataBlock > 65535) return failure("unsupported", "the parameter section would be too large");
  if (dataStartValue != std::string::npos) {
    Record& d = out[dataStartValue];
    if (d.body.size() >= 4 && d.body[1] == 0 && static_cast<std::int8_t>(d.body[0]) == 2) {
      std::vector<std::uint8_t> v;
      e.put16(v, static_cast<unsigned>(newDataBlock));
      d.body = paramBody(2, {}, v, d.body);
      serialise(section);  // same length
    }
  }

  // ---- the file ---------------------------------------------------------------------------
  const std::size_t word = floatStorage ? 4 : 2;
  const std::size_t oldStride = word * (4 * P + analogPerFrame);
  const std::size_t newStride = word * (4 * total + analogPerFrame);
  const std::size_t oldData = (dataBlock - 1) * kBlock;
  const std::size_t F = static_cast<std::size_t>(trial.frames);
  if (dataBlock < 2 || oldData + F * oldStride > size)
    return failure("unsupported", "the data section is not where the header says, or is shorter than the frames read");
  C3dAppendOutcome o;
  std::vector<std::uint8_t>& b = o.bytes;
  const std::size_t dataBytes = F * newStride;
  b.assign((newDataBlock - 1) * kBlock + ((dataBytes + kBlock - 1) / kBlock) * kBlock, 0);
  std::memcpy(b.data(), bytes, std::min(pstart, size));  // header (and anything before the parameters)
  e.set16(b.data() + 2, static_cast<unsigned>(total));
  e.set16(b.data() + 16, static_cast<unsigned>(newDataBlock));
  std::memcpy(b.data() + pstart, bytes + pstart, 4);
  b[pstart + 2] = static_cast<std::uint8_t>(paramBlocks);
  std::memcpy(b.data() + pstart + 4, section.data(), section.size());
  const std::size_t newData = (newDataBlock - 1) * kBlock;
  for (std::size_t f = 0; f < F; ++f) {
    const std::uint8_t* src = bytes + oldData + f * oldStride;
    std::uint8_t* dst = b.data() + newData + f * newStride;
    std::memcpy(dst, src, word * 4 * P);
    std::uint8_t* q = dst + word * 4 * P;
    for (std::size_t m = 0; m < N; ++m, q += 4 * word) {
      const double* p = &added.xyz[(f * N + m) * 3];
      bool visible = std::isfinite(p[0]) && std::isfinite(p[1]) && std::isfinite(p[2]);
      double v[3] = {p[0] / mmPerUnit, p[1] / mmPerUnit, p[2] / mmPerUnit};
      if (floatStorage) {
        for (int k = 0; k < 3; ++k) encodeC3dFloat(q + 4 * k, visible ? v[k] : 0.0, e.proc);
        encodeC3dFloat(q + 12, visible ? 0.0 : -1.0, e.proc);
      } else {
        long c[3] = {0, 0, 0};
        for (int k = 0; k < 3 && visible; ++k) {
          const double count = std::round(v[k] / scale);
          if (!(std::fabs(count) <= 32767)) {
            visible = false;
            ++o.samplesOutOfRange;
          } else {
            c[k] = static_cast<long>(count);
          }
        }
        for (int k = 0; k < 3; ++k) e.set16(q + 2 * k, visible ? static_cast<unsigned>(c[k]) & 0xffffu : 0u);
        e.set16(q + 6, visible ? 0u : 0xffffu);
      }
    }
    std::memcpy(q, src + word * 4 * P, word * analogPerFrame);
  }
  o.ok = true;
  return o;
}

}  // namespace jointfit
