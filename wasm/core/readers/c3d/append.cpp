// Appending points to a C3D file (c3d.org "The C3D File Format User Guide", 2008: header
// words, parameter records, frame layout). The file is first read by this project's reader, so
// the frame count, units, storage and the parameter records agree with what every other part of
// jointfit sees; then the records the reader's walk found are re-linked one by one and the data
// section re-strided. Steps, each a member of Appender: read (the file and the request), take
// the records, the POINT label and description series, re-link, serialise, write the file.
#include "readers/c3d/append.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <string>
#include <vector>

#include "readers/c3d/format.h"
#include "readers/c3d/parameters.h"
#include "readers/c3d/reader.h"
#include "readers/c3d/writer.h"
#include "readers/reader_util.h"
#include "readers/recording.h"

namespace jointfit {
namespace {

using namespace readers_detail;
using c3d::kBlock;
using c3d::Processor;
constexpr std::size_t kRowsPerLabelParam = 255;  // a char matrix dimension is one byte

C3dAppendOutcome failure(const char* code, std::string message) {
  C3dAppendOutcome o;
  o.code = code;
  o.message = std::move(message);
  return o;
}

/// One parameter-section record as it will be written: the name-length byte (its sign is the
/// lock flag), the id byte (negative: a group), the name as stored, and everything after the
/// next-offset word.
struct Record {
  std::int8_t nameLen = 0;
  std::int8_t id = 0;
  std::string name;
  std::vector<std::uint8_t> body;
  bool isGroup() const { return id < 0; }
};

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

/// Labels (or descriptions) of one POINT series, LABELS, LABELS2, ...: the rows, the widest row,
/// and the body of the first record (whose description the rewrite keeps).
struct Series {
  bool present = false;
  std::vector<std::string> rows;
  std::size_t width = 1;
  std::vector<std::uint8_t> firstBody;
};

class Appender {
 public:
  Appender(const std::uint8_t* bytes, std::size_t size, const AddedPoints& added)
      : bytes_(bytes), size_(size), added_(added) {}
  C3dAppendOutcome run();

 private:
  const std::uint8_t* bytes_;
  std::size_t size_;
  const AddedPoints& added_;
  C3dAppendOutcome failure_;

  // decided by the steps, in the order they run
  ReadOutcome read_;
  c3d::Layout layout_;
  std::size_t N_ = 0, P_ = 0, total_ = 0;  ///< added, original and all points
  std::vector<Record> records_;            ///< the walk's records, as stored
  int pointGroup_ = 0;
  std::vector<Record> out_;                ///< the records to write
  std::size_t dataStartRecord_ = std::string::npos;  ///< index into out_ of POINT:DATA_START
  std::vector<std::uint8_t> section_;
  std::size_t paramBlocks_ = 0, newDataBlock_ = 0;

  bool failWith(const char* code, std::string message) {
    failure_ = failure(code, std::move(message));
    return false;
  }
  bool readFile();
  bool checkRequest();
  bool takeRecords();
  bool checkPointCount();
  Series collectSeries(const char* base) const;
  std::vector<Record> seriesRecords(const char* base, const Series& s) const;
  bool relink();
  void serialise();
  bool layOut();
  void writeFile(C3dAppendOutcome& o) const;
  void writeAddedPoints(std::uint8_t* q, std::size_t f, double mmPerUnit, int& outOfRange) const;
};

// ---- step: read the file (the reader decides frames, units, storage and records) ------------
bool Appender::readFile() {
  if (!bytes_ || size_ < kBlock + 4) return failWith("not-c3d", "the file is too short to be a C3D file");
  read_ = c3d::readWithLayout(bytes_, size_, layout_);
  if (!read_.ok) return failWith(read_.error.code.c_str(), read_.error.message);
  P_ = layout_.points;
  return true;
}

// ---- step: the request against the trial read ----------------------------------------------
bool Appender::checkRequest() {
  const Trial& trial = read_.recording.trial;
  N_ = added_.labels.size();
  if (N_ == 0) return failWith("invalid-input", "no points to add");
  if (added_.frames != trial.frames || added_.xyz.size() != static_cast<std::size_t>(trial.frames) * N_ * 3)
    return failWith("invalid-input", format("the added points have %d frames (%zu values) but the file has %d frames",
                                            added_.frames, added_.xyz.size(), trial.frames));
  if (!added_.descriptions.empty() && added_.descriptions.size() != N_)
    return failWith("invalid-input", "give one description per added point (or none)");
  for (std::size_t i = 0; i < N_; ++i) {
    const std::string& l = added_.labels[i];
    if (l.empty() || l.size() > 255 || cleanText(l) != l)
      return failWith("invalid-input", format("added point %zu: the label '%s' must be 1-255 printable characters without leading or trailing blanks", i + 1, l.c_str()));
    if (trial.find(l) >= 0) return failWith("invalid-input", format("the file already has a point labelled %s", l.c_str()));
    for (std::size_t j = 0; j < i; ++j)
      if (added_.labels[j] == l) return failWith("invalid-input", format("the added label %s appears twice", l.c_str()));
  }
  return true;
}

// ---- step: the records the reader's walk found, as stored ------------------------------------
bool Appender::takeRecords() {
  const c3d::Layout& L = layout_;
  if (L.paramBlock < 2 || L.paramStart + 4 > size_)
    return failWith("unsupported", format("the parameter section starts at block %zu; only files with the header in block 1 and the parameters after it can be rewritten", L.paramBlock));
  for (const c3d::ParameterRecord& r : L.records) {
    const std::size_t bodyLen = c3d::recordBodyLength(bytes_, r, L.paramEnd);
    if (bodyLen == 0)
      return failWith("unsupported", format("the length of parameter record '%s' at byte %zu cannot be told from its next-offset (%d) or its contents; this file cannot be rewritten safely",
                                            r.name.c_str(), r.pos, r.next));
    Record rec;
    rec.nameLen = static_cast<std::int8_t>(r.nameLength);
    rec.id = static_cast<std::int8_t>(r.id);
    rec.name.assign(reinterpret_cast<const char*>(bytes_ + r.pos + 2), static_cast<std::size_t>(std::abs(r.nameLength)));
    rec.body.assign(bytes_ + r.offPos + 2, bytes_ + r.offPos + 2 + bodyLen);
    records_.push_back(std::move(rec));
  }
  for (const auto& r : records_)
    if (r.isGroup() && iequals(r.name, "POINT")) pointGroup_ = -r.id;
  if (pointGroup_ == 0) return failWith("unsupported", "the file has no POINT group to add points to");
  return checkPointCount();
}

/// POINT:USED and the header's point count must both be the points the data section holds.
bool Appender::checkPointCount() {
  for (const c3d::ParameterRecord& r : layout_.records) {
    if (r.id != pointGroup_ || !r.wellFormed || r.name != "USED" || r.type != 2 || r.ndims != 0) continue;
    const unsigned used = c3d::readU16(bytes_ + r.dataOff, layout_.proc);
    if (used != P_)
      return failWith("unsupported", format("POINT:USED (%u) disagrees with the %zu points read; this file cannot be rewritten safely", used, P_));
  }
  if (layout_.headerPoints != P_)
    return failWith("unsupported", format("the header says %zu points but %zu were read; this file cannot be rewritten safely", layout_.headerPoints, P_));
  return true;
}

// ---- step: the POINT label and description series -------------------------------------------
Series Appender::collectSeries(const char* base) const {
  Series s;
  std::vector<std::pair<int, const Record*>> parts;
  for (const auto& r : records_)
    if (!r.isGroup() && r.id == pointGroup_) {
      int k = seriesIndex(r.name, base);
      if (k) parts.emplace_back(k, &r);
    }
  std::sort(parts.begin(), parts.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
  for (const auto& [k, r] : parts) {
    if (k == 1) s.firstBody = r->body;
    const auto rr = charRows(r->body);
    if (!rr.empty()) s.width = std::max(s.width, rr[0].size());
    s.rows.insert(s.rows.end(), rr.begin(), rr.end());
  }
  s.present = !parts.empty();
  return s;
}

/// The series as records of at most 255 rows each (LABELS, LABELS2, ...).
std::vector<Record> Appender::seriesRecords(const char* base, const Series& s) const {
  std::vector<Record> out;
  for (std::size_t start = 0, k = 1; start < s.rows.size(); start += kRowsPerLabelParam, ++k) {
    std::vector<std::string> part(s.rows.begin() + static_cast<long>(start),
                                  s.rows.begin() + static_cast<long>(std::min(s.rows.size(), start + kRowsPerLabelParam)));
    Record r;
    r.name = k == 1 ? std::string(base) : std::string(base) + std::to_string(k);
    r.nameLen = static_cast<std::int8_t>(r.name.size());
    r.id = static_cast<std::int8_t>(pointGroup_);
    r.body = paramBody(-1, {static_cast<int>(s.width), static_cast<int>(part.size())}, charMatrixData(part, s.width),
                       k == 1 ? s.firstBody : std::vector<std::uint8_t>{});
    out.push_back(std::move(r));
  }
  return out;
}

// ---- step: re-link (the file's records with the POINT series and USED replaced) --------------
bool Appender::relink() {
  Series labels = collectSeries("LABELS");
  Series descs = collectSeries("DESCRIPTIONS");
  if (!labels.present) {
    // No LABELS parameter: the reader names the points M001... after their position; writing those
    // names keeps the labels every reader sees the same once LABELS exists for the added points.
    for (std::size_t i = 0; i < P_; ++i) labels.rows.push_back(format("M%03zu", i + 1));
    labels.width = std::max<std::size_t>(labels.width, 4);
  }
  labels.rows.resize(P_, std::string());
  for (const auto& l : added_.labels) {
    labels.rows.push_back(l);
    labels.width = std::max(labels.width, l.size());
  }
  if (descs.present) {
    descs.rows.resize(P_, std::string());
    for (std::size_t i = 0; i < N_; ++i) {
      std::string d = added_.descriptions.empty() ? std::string() : added_.descriptions[i].substr(0, 255);
      descs.rows.push_back(d);
      descs.width = std::max(descs.width, d.size());
    }
  }
  const std::vector<Record> newLabels = seriesRecords("LABELS", labels);
  const std::vector<Record> newDescs = descs.present ? seriesRecords("DESCRIPTIONS", descs) : std::vector<Record>{};

  total_ = P_ + N_;
  if (total_ > 32767) return failWith("unsupported", format("%zu points do not fit POINT:USED", total_));
  bool labelsPlaced = false, descsPlaced = false;
  for (const auto& r : records_) {
    if (!r.isGroup() && r.id == pointGroup_) {
      if (seriesIndex(r.name, "LABELS")) {
        if (!labelsPlaced) out_.insert(out_.end(), newLabels.begin(), newLabels.end());
        labelsPlaced = true;
        continue;
      }
      if (descs.present && seriesIndex(r.name, "DESCRIPTIONS")) {
        if (!descsPlaced) out_.insert(out_.end(), newDescs.begin(), newDescs.end());
        descsPlaced = true;
        continue;
      }
      if (iequals(r.name, "USED")) {
        Record u = r;
        std::vector<std::uint8_t> v;
        c3d::appendU16(v, static_cast<unsigned>(total_), layout_.proc);
        u.body = paramBody(2, {}, v, r.body);
        out_.push_back(std::move(u));
        continue;
      }
      if (iequals(r.name, "DATA_START")) dataStartRecord_ = out_.size();
    }
    out_.push_back(r);
  }
  if (!labelsPlaced) out_.insert(out_.end(), newLabels.begin(), newLabels.end());
  return true;
}

// ---- step: serialise (each next-offset points at the following record; the last is 0) -------
void Appender::serialise() {
  c3d::ParameterWriter w(layout_.proc);
  for (const Record& r : out_) w.record(r.nameLen, r.id, r.name, r.body);
  w.finish();
  section_ = std::move(w.bytes);
}

/// The blocks of the new parameter section and POINT:DATA_START pointing past them.
bool Appender::layOut() {
  serialise();
  paramBlocks_ = (4 + section_.size() + kBlock - 1) / kBlock;
  newDataBlock_ = layout_.paramBlock + paramBlocks_;
  if (paramBlocks_ > 255 || newDataBlock_ > 65535) return failWith("unsupported", "the parameter section would be too large");
  if (dataStartRecord_ != std::string::npos) {
    Record& d = out_[dataStartRecord_];
    if (d.body.size() >= 4 && d.body[1] == 0 && static_cast<std::int8_t>(d.body[0]) == 2) {
      std::vector<std::uint8_t> v;
      c3d::appendU16(v, static_cast<unsigned>(newDataBlock_), layout_.proc);
      d.body = paramBody(2, {}, v, d.body);
      serialise();  // same length
    }
  }
  const std::size_t F = layout_.frames;
  if (layout_.dataOff + F * layout_.stride > size_)
    return failWith("unsupported", "the data section is not where the header says, or is shorter than the frames read");
  return true;
}

// ---- step: the file (header, parameters, frames with the added points) ----------------------
void Appender::writeFile(C3dAppendOutcome& o) const {
  const c3d::Layout& L = layout_;
  const std::size_t word = L.word, apf = L.analogPerFrame;
  const std::size_t oldStride = L.stride;
  const std::size_t newStride = word * (4 * total_ + apf);
  const std::size_t F = L.frames, pstart = L.paramStart;
  const std::size_t dataBytes = F * newStride;
  std::vector<std::uint8_t>& b = o.bytes;
  b.assign((newDataBlock_ - 1) * kBlock + ((dataBytes + kBlock - 1) / kBlock) * kBlock, 0);
  std::memcpy(b.data(), bytes_, std::min(pstart, size_));  // header (and anything before the parameters)
  c3d::writeU16(b.data() + 2, static_cast<unsigned>(total_), L.proc);
  c3d::writeU16(b.data() + 16, static_cast<unsigned>(newDataBlock_), L.proc);
  std::memcpy(b.data() + pstart, bytes_ + pstart, 4);
  b[pstart + 2] = static_cast<std::uint8_t>(paramBlocks_);
  std::memcpy(b.data() + pstart + 4, section_.data(), section_.size());
  const std::string& units = read_.recording.sourceUnits;
  const double mmPerUnit = units.empty() || unitFactor(units) <= 0 ? 1.0 : unitFactor(units);
  const std::size_t newData = (newDataBlock_ - 1) * kBlock;
  for (std::size_t f = 0; f < F; ++f) {
    const std::uint8_t* src = bytes_ + L.dataOff + f * oldStride;
    std::uint8_t* dst = b.data() + newData + f * newStride;
    std::memcpy(dst, src, word * 4 * P_);
    writeAddedPoints(dst + word * 4 * P_, f, mmPerUnit, o.samplesOutOfRange);
    std::memcpy(dst + word * 4 * total_, src + word * 4 * P_, word * apf);
  }
}

/// The added points of frame f in the file's storage, units and processor.
void Appender::writeAddedPoints(std::uint8_t* q, std::size_t f, double mmPerUnit, int& outOfRange) const {
  const Processor proc = layout_.proc;
  for (std::size_t m = 0; m < N_; ++m, q += 4 * layout_.word) {
    const double* p = &added_.xyz[(f * N_ + m) * 3];
    bool visible = std::isfinite(p[0]) && std::isfinite(p[1]) && std::isfinite(p[2]);
    const double v[3] = {p[0] / mmPerUnit, p[1] / mmPerUnit, p[2] / mmPerUnit};
    if (layout_.isFloat) {
      c3d::writeFloatSample(q, v, visible, proc);
      continue;
    }
    long c[3] = {0, 0, 0};
    for (int k = 0; k < 3 && visible; ++k) {
      const double count = std::round(v[k] / layout_.absScale);
      if (!(std::fabs(count) <= 32767)) {
        visible = false;
        ++outOfRange;
      } else {
        c[k] = static_cast<long>(count);
      }
    }
    c3d::writeIntSample(q, c, visible, proc);
  }
}

C3dAppendOutcome Appender::run() {
  if (!readFile() || !checkRequest() || !takeRecords() || !relink() || !layOut()) return std::move(failure_);
  C3dAppendOutcome o;
  writeFile(o);
  o.ok = true;
  return o;
}

}  // namespace

C3dAppendOutcome appendC3dPoints(const std::uint8_t* bytes, std::size_t size, const AddedPoints& added) {
  return Appender(bytes, size, added).run();
}

}  // namespace jointfit
