// C3D reader (c3d.org "The C3D File Format User Guide", 2008 edition, plus the quirks other
// readers' bug trackers record; see docs/methods.md §6 and docs/formats.md). The numbers go
// through the codec of format.h and the parameter section through the one walk of parameters.h.
//
// Layout: a 512-byte header (block 1), a parameter section starting at the block named by header
// byte 0, and a data section starting at header word 9. Every integer is 16-bit in the byte order
// of the processor named by parameter-header byte 3 (84 Intel LE, 85 DEC LE with VAX floats,
// 86 MIPS BE). A frame is points x 4 values (x, y, z, residual word) then analog samples, each
// value int16 (POINT:SCALE > 0, coordinates = value x scale) or float (scale < 0).
//
// Robustness: every size read from the file is checked against the bytes that remain before it
// is used to allocate or index; the parameter walk only moves forward and stops at a zero,
// negative or out-of-section next-offset; frames are clamped to the bytes present.
//
// The read is a sequence of named steps, each a member of C3dReader, in file order: header,
// parameters, storage (scale, data start), point count, frame count, timing (first frame, rate),
// units, labels (markers apart from model outputs), data, analog, events. Each step either
// records what it decided in the reader's state (notes in the order the steps run) or fails
// with a ReadError. The data step decodes every frame straight into the Trial's final layout
// with a kernel specialised per processor and storage, from the file's bytes in memory or, for
// a ByteSource (the page's buffer outside the wasm heap), from a small window refilled per run of
// frames, so the whole file is never copied.
#include "readers/c3d/reader.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <exception>
#include <map>
#include <new>
#include <string>
#include <string_view>
#include <vector>

#include "readers/reader_util.h"
#include "readers/recording.h"

namespace jointfit {
namespace {

using namespace readers_detail;

using c3d::Decoder;
using c3d::kBlock;
using Proc = c3d::Processor;
using Param = c3d::ParameterRecord;

/// The parameters of the walk's records, looked up by group and name (the first that matches).
class Params {
 public:
  std::vector<Param> list;  ///< every record of the walk, groups and malformed parameters too

  const Param* find(std::string_view group, std::string_view name) const {
    for (const auto& p : list)
      if (p.isParameter() && p.wellFormed && p.group == group && p.name == name) return &p;
    return nullptr;
  }
  bool has(std::string_view group, std::string_view name) const { return find(group, name) != nullptr; }
};

/// The words of the 512-byte file header the steps use.
struct Header {
  std::size_t paramBlock = 0;
  std::size_t dataBlock = 0;
  std::size_t points = 0;
  std::size_t analogPerFrame = 0;  ///< channels x samples per point frame
  long first = 0;
  long last = 0;
  double scale = 0;
  std::size_t analogSamples = 0;
  double rate = 0;
};

/// How many frames the file claims, and who says so (the frame-count step).
struct FrameClaim {
  long hdrFrames = 0;
  double claim = 0;
  std::string source = "the header";
  double paramFrames = 0;
  bool saturated = false;
  long long trialStart = -1;
};

/// Bytes per sample and per frame, and where the frames start (the storage step).
struct Storage {
  bool isFloat = false;
  double absScale = 1;
  std::size_t word = 2;
  std::size_t dataOff = 0;
  std::size_t available = 0;
  std::size_t stride(std::size_t points, std::size_t analogPerFrame) const {
    return word * (4 * points + analogPerFrame);
  }
};

class C3dReader {
 public:
  C3dReader(const std::uint8_t* bytes, std::size_t size, const ProgressFn& progress, const ReadOptions& options)
      : b_(bytes), n_(size), progress_(progress), options_(options) {}
  /// Reads through a source: only the header and parameter section are held, plus a window.
  C3dReader(const ByteSource& source, const ProgressFn& progress, const ReadOptions& options)
      : b_(nullptr), n_(source.size()), progress_(progress), options_(options), source_(&source) {}

  ReadOutcome read();
  /// After a successful read(): what the steps decided about the file's sections.
  void layout(c3d::Layout& out);

 private:
  const std::uint8_t* b_;  ///< the file, or (with a source) its first head_.size() bytes
  std::size_t n_;          ///< bytes in the file
  const ProgressFn& progress_;
  const ReadOptions& options_;
  const ByteSource* source_ = nullptr;
  std::vector<std::uint8_t> head_;  ///< with a source: bytes [0, head_.size()) of the file
  Decoder d_{nullptr, 0, Proc::Intel};
  Params params_;
  std::vector<std::string> notes_;
  ReadOutcome failure_;

  // state decided by the steps, in the order they run
  Header hdr_;
  std::size_t pstart_ = 0, pend_ = 0;
  Storage st_;
  std::size_t points_ = 0;
  bool hasUsed_ = false;
  double used_ = 0;
  FrameClaim fc_;
  std::size_t frames_ = 0;
  std::size_t stride_ = 0;
  double rate_ = 0;
  double factor_ = 1.0;
  std::vector<std::string> labels_;
  std::vector<int> kind_;             ///< per point: -1 marker, else index into kKindNames
  std::vector<std::int64_t> dest_;    ///< per point: marker column j >= 0, or model column -1 - j
  std::size_t invalid_ = 0, nonFinite_ = 0;

  bool failWith(const char* code, std::string message, std::size_t offset) {
    failure_ = fail(code, std::move(message), offset);
    return false;
  }
  /// With a source: makes bytes [0, min(upTo, n_)) of the file readable through b_.
  void ensureHead(std::size_t upTo);

  bool readHeader();
  void readParameters();
  bool readStorage();
  void readPointCount();
  void claimFrames();
  bool readFrameCount();
  void readTiming(Trial& trial);
  void readUnits(Recording& rec);
  bool readLabels(Recording& rec);
  void readData(Recording& rec);
  template <Proc P, bool Float, bool Extras>
  void decodeFrames(const std::uint8_t* fp, std::size_t f0, std::size_t count, Recording& rec);
  void readAnalog(Recording& rec);
  void readEvents(Recording& rec);

  // Typed accessors (first element). Return false when absent or of no usable type.
  bool getNumber(const Param* p, std::size_t index, double& v) const {
    if (!p || index >= p->count) return false;
    if (p->type == 2) {
      v = d_.i16(p->dataOff + 2 * index);
      return true;
    }
    if (p->type == 4) {
      v = d_.f32(p->dataOff + 4 * index);
      return std::isfinite(v);
    }
    if (p->type == 1) {
      v = static_cast<std::int8_t>(b_[p->dataOff + index]);
      return true;
    }
    return false;
  }
  /// int16 parameters read as unsigned 16-bit (counts above 32767 are stored that way).
  bool getCount(const Param* p, double& v) const {
    if (!p || p->count == 0) return false;
    if (p->type == 2) {
      v = d_.u16(p->dataOff);
      return true;
    }
    if (p->type == 1) {
      v = b_[p->dataOff];
      return true;
    }
    if (!getNumber(p, 0, v) || !(v >= 0)) return false;
    v = static_cast<double>(clampCount(std::floor(v)));  // a float count: keep it castable
    return true;
  }
  std::vector<std::string> getStrings(const Param* p, std::size_t maxCount) const {
    std::vector<std::string> out;
    if (!p || p->type != -1) return out;
    if (p->ndims == 0) return out;
    std::size_t width = static_cast<std::size_t>(p->dims[0]);
    if (width == 0) return out;
    std::size_t rows = p->count / width;
    if (p->ndims == 1) rows = 1;
    rows = std::min(rows, maxCount);
    out.reserve(rows);
    for (std::size_t r = 0; r < rows; ++r)
      out.push_back(cleanText(std::string_view(reinterpret_cast<const char*>(b_ + p->dataOff + r * width), width)));
    return out;
  }
  std::string getString(const Param* p) const {
    if (!p || p->type != -1 || p->count == 0) return std::string();
    std::size_t width = p->ndims == 0 ? p->count : static_cast<std::size_t>(p->dims[0]);
    width = std::min(width, p->count);
    return cleanText(std::string_view(reinterpret_cast<const char*>(b_ + p->dataOff), width));
  }
  /// Labels of a group: LABELS, then LABELS2, LABELS3, ... (the >255 continuation).
  std::vector<std::string> getLabelList(std::string_view group, std::size_t maxCount) const {
    std::vector<std::string> out = getStrings(params_.find(group, "LABELS"), maxCount);
    for (int k = 2; k < 1000 && out.size() < maxCount; ++k) {
      const Param* p = params_.find(group, "LABELS" + std::to_string(k));
      if (!p) break;
      auto more = getStrings(p, maxCount - out.size());
      out.insert(out.end(), more.begin(), more.end());
    }
    return out;
  }
};


void C3dReader::ensureHead(std::size_t upTo) {
  if (!source_) return;
  upTo = std::min(upTo, n_);
  if (upTo > head_.size()) {
    const std::size_t have = head_.size();
    head_.resize(upTo);
    source_->copy(have, upTo - have, head_.data() + have);
  }
  b_ = head_.data();
  d_.p = b_;
}

// ---- step: header --------------------------------------------------------------------------
// The key byte, the parameter section's block (header byte 0) and processor (its byte 3), and
// the header words.
bool C3dReader::readHeader() {
  ensureHead(kBlock);
  if (n_ == 0) return failWith("empty", "the file is empty (0 bytes)", 0);
  if (n_ < 2) return failWith("truncated", format("the file has %zu byte; a C3D header needs 512", n_), 0);
  if (b_[1] != 0x50)
    return failWith("not-c3d",
                    format("byte 1 is 0x%02x, not the C3D key 0x50: this is not a C3D file", b_[1]), 1);
  if (n_ < kBlock)
    return failWith("truncated", format("the file has %zu bytes; a C3D header needs 512", n_), n_);
  hdr_.paramBlock = b_[0];
  if (hdr_.paramBlock == 0)
    return failWith("bad-header", "header byte 0 (first parameter block) is 0; blocks count from 1", 0);
  pstart_ = (hdr_.paramBlock - 1) * kBlock;
  if (pstart_ + 4 > n_)
    return failWith("truncated",
                    format("the parameter section starts at block %zu (byte %zu), past the end of the "
                           "file (%zu bytes)",
                           hdr_.paramBlock, pstart_, n_),
                    pstart_);
  ensureHead(pstart_ + 4);
  int procByte = b_[pstart_ + 3];
  if (procByte < 84 || procByte > 86)
    return failWith("bad-header",
                    format("processor type byte %d at byte %zu is not 84 (Intel), 85 (DEC) or 86 (MIPS)",
                           procByte, pstart_ + 3),
                    pstart_ + 3);
  d_ = Decoder{b_, n_, static_cast<Proc>(procByte)};
  // (Qualisys and c3d.org Sample08 have 0 in parameter-header bytes 0-1: harmless, not checked)
  hdr_.dataBlock = d_.u16(16);
  hdr_.points = d_.u16(2);
  hdr_.analogPerFrame = d_.u16(4);
  hdr_.first = d_.u16(6);
  hdr_.last = d_.u16(8);
  hdr_.scale = d_.f32(12);
  hdr_.analogSamples = d_.u16(18);
  hdr_.rate = d_.f32(20);
  return true;
}

// ---- step: parameters ----------------------------------------------------------------------
// Bound of the parameter section: its declared block count, at least up to the data start when
// that lies after it, never past the file. Then the walk.
void C3dReader::readParameters() {
  std::size_t paramBlocks = b_[pstart_ + 2];
  pend_ = pstart_ + paramBlocks * kBlock;
  if (hdr_.dataBlock > hdr_.paramBlock) pend_ = std::max(pend_, (hdr_.dataBlock - 1) * kBlock);
  if (paramBlocks == 0 && hdr_.dataBlock <= hdr_.paramBlock) pend_ = n_;
  pend_ = std::min(pend_, n_);
  if (pend_ < pstart_ + 4) pend_ = std::min(n_, pstart_ + kBlock);
  ensureHead(pend_);
  params_.list = c3d::walkParameters(b_, pstart_, pend_, d_.proc, notes_);
}

// ---- step: storage (scale, int16 or float, data start) ------------------------------------
bool C3dReader::readStorage() {
  double scale = hdr_.scale;
  double paramScale = 0;
  bool hasParamScale = getNumber(params_.find("POINT", "SCALE"), 0, paramScale);
  if (!std::isfinite(scale) || scale == 0) {
    if (hasParamScale && paramScale != 0) {
      scale = paramScale;
    } else {
      scale = -1.0;
      notes_.push_back("neither the header nor POINT:SCALE gives a non-zero scale; assumed float storage");
    }
  } else if (hasParamScale && std::fabs(paramScale - scale) > 1e-6 * std::fabs(scale)) {
    // c3d.org Sample06 (MACsample.c3d) has POINT:SCALE 0.0215 but header 0.0551; the header's
    // gives a body-sized skeleton, so the header wins.
    notes_.push_back(format("POINT:SCALE %g differs from the header scale %g; used the header's%s",
                            paramScale, scale, scale < 0 ? " (float storage: it only scales residuals)" : ""));
  }
  st_.isFloat = scale < 0;
  st_.absScale = std::fabs(scale);
  st_.word = st_.isFloat ? 4 : 2;

  const std::size_t dataBlock = hdr_.dataBlock;
  double pds = 0;
  bool hasPds = getCount(params_.find("POINT", "DATA_START"), pds);
  if (dataBlock >= 2 && (dataBlock - 1) * kBlock < n_) {
    st_.dataOff = (dataBlock - 1) * kBlock;
  } else if (hasPds && pds >= 2 && (pds - 1) * kBlock < n_) {
    st_.dataOff = (static_cast<std::size_t>(pds) - 1) * kBlock;
    notes_.push_back(format("header data-start block %zu is unusable; used POINT:DATA_START %g",
                            dataBlock, pds));
  } else {
    return failWith("truncated",
                    format("the data section (header word 9: block %zu, byte %zu) starts at or past "
                           "the end of the file (%zu bytes)",
                           dataBlock, dataBlock ? (dataBlock - 1) * kBlock : 0, n_),
                    16);
  }
  st_.available = n_ - st_.dataOff;
  return true;
}

// ---- step: point count (POINT:USED over the header's word 2) -------------------------------
void C3dReader::readPointCount() {
  points_ = hdr_.points;
  hasUsed_ = getCount(params_.find("POINT", "USED"), used_);
  if (hasUsed_) points_ = static_cast<std::size_t>(used_);
}

// ---- step: frame count ---------------------------------------------------------------------
// The claim: the header's range, POINT:FRAMES (16-bit, possibly saturated, or float),
// POINT:LONG_FRAMES, and TRIAL:ACTUAL_START/END_FIELD when the others look saturated.
void C3dReader::claimFrames() {
  FrameClaim& c = fc_;
  c.hdrFrames = hdr_.last >= hdr_.first ? hdr_.last - hdr_.first + 1 : 0;
  c.claim = static_cast<double>(c.hdrFrames);
  const Param* pFrames = params_.find("POINT", "FRAMES");
  c.saturated = hdr_.last == 65535 || hdr_.last < hdr_.first;
  if (pFrames && (pFrames->type == 4 ? getNumber(pFrames, 0, c.paramFrames) : getCount(pFrames, c.paramFrames))) {
    c.claim = std::floor(c.paramFrames);
    c.source = "POINT:FRAMES";
    c.saturated = pFrames->type != 4 && c.paramFrames >= 65535;
    if (pFrames->type == 2 && c.paramFrames >= 32767 && c.paramFrames < 65535 && c.hdrFrames > 0 &&
        static_cast<double>(c.hdrFrames) != c.paramFrames)
      c.saturated = true;
  }
  double longFrames = 0;
  if (getNumber(params_.find("POINT", "LONG_FRAMES"), 0, longFrames) && longFrames > c.claim) {
    c.claim = std::floor(longFrames);
    c.source = "POINT:LONG_FRAMES";
    c.saturated = false;
  }
  // TRIAL:ACTUAL_START_FIELD / ACTUAL_END_FIELD: two 16-bit words each (low, high).
  long long trialEnd = -1;
  {
    const Param* ps = params_.find("TRIAL", "ACTUAL_START_FIELD");
    const Param* pe = params_.find("TRIAL", "ACTUAL_END_FIELD");
    if (ps && pe && ps->type == 2 && pe->type == 2 && ps->count >= 1 && pe->count >= 1) {
      c.trialStart = d_.u16(ps->dataOff) + (ps->count >= 2 ? 65536LL * d_.u16(ps->dataOff + 2) : 0);
      trialEnd = d_.u16(pe->dataOff) + (pe->count >= 2 ? 65536LL * d_.u16(pe->dataOff + 2) : 0);
    }
  }
  if (c.trialStart >= 0 && trialEnd >= c.trialStart) {
    double trialFrames = static_cast<double>(trialEnd - c.trialStart + 1);
    if (c.saturated && trialFrames > c.claim) {
      c.claim = trialFrames;
      c.source = "TRIAL:ACTUAL_START/END_FIELD";
      c.saturated = false;
    } else if (trialFrames != c.claim) {
      notes_.push_back(format("TRIAL:ACTUAL_START_FIELD..ACTUAL_END_FIELD (%lld..%lld) disagrees with "
                              "the %.15g frames of %s; ignored",
                              c.trialStart, trialEnd, c.claim, c.source.c_str()));
    }
  }
}

// Point count against the claim, then the frames the bytes hold.
bool C3dReader::readFrameCount() {
  FrameClaim& c = fc_;
  const std::size_t hdrPoints = hdr_.points, apf = hdr_.analogPerFrame, available = st_.available;
  // Point count: USED unless only the header's count fits the claimed frames in the file
  // (c3d.org Sample27 kyowadengyo.c3d: POINT:USED 12, header 11, data sized for 11).
  if (hasUsed_ && points_ != hdrPoints && c.claim > 0) {
    std::size_t sUsed = st_.stride(points_, apf), sHdr = st_.stride(hdrPoints, apf);
    bool usedFits = sUsed > 0 && static_cast<double>(available / sUsed) >= c.claim;
    bool hdrFits = sHdr > 0 && static_cast<double>(available / sHdr) >= c.claim;
    if (!usedFits && hdrFits && hdrPoints > 0) {
      notes_.push_back(format("POINT:USED says %zu points but the header says %zu, and only %zu "
                              "fit the %.15g frames in the file; read %zu",
                              points_, hdrPoints, hdrPoints, c.claim, hdrPoints));
      points_ = hdrPoints;
    } else {
      notes_.push_back(format("POINT:USED (%zu points) differs from the header (%zu); used POINT:USED",
                              points_, hdrPoints));
    }
  }
  if (points_ == 0) {
    std::string extra = params_.has("ROTATION", "USED") || params_.has("ROTATION", "LABELS")
                            ? " (it holds a ROTATION section: segment poses, not markers)"
                            : "";
    return failWith("no-markers",
                    format("the C3D file has no 3D points (POINT:USED = %zu, header = %zu)%s",
                           hasUsed_ ? static_cast<std::size_t>(used_) : hdrPoints, hdrPoints, extra.c_str()),
                    2);
  }
  stride_ = st_.stride(points_, apf);
  const std::size_t fit = available / stride_;
  const std::size_t dataOff = st_.dataOff;
  if (c.saturated && static_cast<double>(fit) > c.claim) {
    notes_.push_back(format("the frame count of %s (%.15g) looks saturated at 16 bits and no "
                            "LONG_FRAMES/TRIAL field gives more; read the %zu frames the bytes hold",
                            c.source.c_str(), c.claim, fit));
    c.claim = static_cast<double>(fit);
  }
  if (c.claim <= 0) {
    if (fit == 0)
      return failWith("truncated",
                      format("the header declares no frames and the data section at byte %zu holds "
                             "no complete frame of %zu bytes",
                             dataOff, stride_),
                      dataOff);
    notes_.push_back(format("the header frame range %ld..%ld is empty; read the %zu frames the bytes hold",
                            hdr_.first, hdr_.last, fit));
    c.claim = static_cast<double>(fit);
  }
  if (static_cast<double>(fit) < c.claim) {
    if (fit == 0)
      return failWith("truncated",
                      format("%s says %.15g frames of %zu bytes but the data section at byte %zu holds "
                             "%zu bytes: not even one frame",
                             c.source.c_str(), c.claim, stride_, dataOff, available),
                      dataOff);
    notes_.push_back(format("%s says %.15g but the file holds %zu frames; read %zu",
                            c.source.c_str(), c.claim, fit, fit));
    frames_ = fit;
  } else {
    frames_ = static_cast<std::size_t>(c.claim);
  }
  if (c.source == "POINT:FRAMES" && c.hdrFrames > 0 && static_cast<double>(c.hdrFrames) != c.paramFrames &&
      !(static_cast<double>(fit) < c.claim && fit == static_cast<std::size_t>(c.hdrFrames)))
    notes_.push_back(format("POINT:FRAMES (%.15g) differs from the header frame range %ld..%ld (%ld frames)",
                            c.paramFrames, hdr_.first, hdr_.last, c.hdrFrames));
  if (frames_ > 2000000000u / std::max<std::size_t>(points_, 1))
    return failWith("too-large", format("%zu frames x %zu points is too large to hold", frames_, points_), 0);
  return true;
}

// ---- step: timing (first frame, rate) ------------------------------------------------------
void C3dReader::readTiming(Trial& trial) {
  long long first = hdr_.first;
  if (fc_.trialStart > 65535 && fc_.trialStart <= static_cast<long long>(kMaxFrameNumber) &&
      fc_.source == "TRIAL:ACTUAL_START/END_FIELD")
    first = fc_.trialStart;
  trial.firstFrame = static_cast<int>(first);
  const double hdrRate = hdr_.rate;
  double rate = 0;
  if (getNumber(params_.find("POINT", "RATE"), 0, rate) && rate > 0) {
    if (std::isfinite(hdrRate) && hdrRate > 0 && std::fabs(hdrRate - rate) > 1e-3 * rate)
      notes_.push_back(format("POINT:RATE %g differs from the header rate %g; used POINT:RATE", rate, hdrRate));
  } else if (std::isfinite(hdrRate) && hdrRate > 0) {
    rate = hdrRate;
    if (!params_.has("POINT", "RATE")) notes_.push_back(format("no POINT:RATE; used the header rate %g Hz", rate));
  } else {
    rate = 0;
    notes_.push_back("the file gives no usable frame rate (header and POINT:RATE); rate left at 0");
  }
  rate_ = rate;
  trial.rateHz = rate;
}

// ---- step: units ---------------------------------------------------------------------------
void C3dReader::readUnits(Recording& rec) {
  const Param* pu = params_.find("POINT", "UNITS");
  std::string units = getString(pu);
  if (!pu) {
    notes_.push_back("no POINT:UNITS; assumed millimetres");
  } else if (units.empty()) {
    notes_.push_back("POINT:UNITS is blank; assumed millimetres");
  } else {
    double f = unitFactor(units);
    rec.sourceUnits = units;
    if (f > 0) {
      factor_ = f;
    } else {
      notes_.push_back(format("POINT:UNITS '%s' is not a length unit this reader knows; assumed millimetres",
                              units.c_str()));
    }
  }
}

// ---- step: labels (markers apart from model outputs) ---------------------------------------
static const char* const kKindParams[] = {"ANGLES", "FORCES", "MOMENTS", "POWERS", "SCALARS"};
static const char* const kKindNames[] = {"angle", "force", "moment", "power", "scalar"};

bool C3dReader::readLabels(Recording& rec) {
  const std::size_t points = points_;
  std::vector<std::string>& labels = labels_;
  labels = getLabelList("POINT", points);
  if (labels.size() < points) {
    if (!params_.has("POINT", "LABELS"))
      notes_.push_back(format("no POINT:LABELS; the %zu points are named M001...", points));
    else
      notes_.push_back(format("POINT:LABELS holds %zu labels for %zu points; the rest are named M###",
                              labels.size(), points));
    for (std::size_t i = labels.size(); i < points; ++i) labels.push_back(format("M%03zu", i + 1));
  }
  // kind per point: -1 marker, else index into kKindNames
  std::vector<int>& kind = kind_;
  kind.assign(points, -1);
  {
    auto stripSubject = [](const std::string& s) {
      std::size_t c = s.find(':');
      return c == std::string::npos ? s : s.substr(c + 1);
    };
    bool anyList = false;
    std::map<std::string, int> byLabel, byBare;
    for (int k = 0; k < 5; ++k) {
      const Param* pl = params_.find("POINT", kKindParams[k]);
      if (!pl) continue;
      anyList = true;
      for (const auto& name : getStrings(pl, 65535)) {
        if (name.empty()) continue;
        byLabel.emplace(name, k);
        byBare.emplace(stripSubject(name), k);
      }
    }
    for (std::size_t i = 0; i < points; ++i) {
      if (labels[i].empty()) continue;
      auto it = byLabel.find(labels[i]);
      if (it != byLabel.end()) {
        kind[i] = it->second;
        continue;
      }
      auto jt = byBare.find(stripSubject(labels[i]));
      if (jt != byBare.end()) kind[i] = jt->second;
    }
    // Vicon convention when the lists are missing but the file declares model-output units:
    // PlugInGait names angles "...Angles", forces "...Force", moments "...Moment", powers "...Power".
    if (!anyList && (params_.has("POINT", "ANGLE_UNITS") || params_.has("POINT", "MOMENT_UNITS"))) {
      auto endsWith = [](const std::string& s, const char* suf) {
        std::size_t m = std::strlen(suf);
        return s.size() > m && s.compare(s.size() - m, m, suf) == 0;
      };
      int found = 0;
      for (std::size_t i = 0; i < points; ++i) {
        const std::string& s = labels[i];
        int k = endsWith(s, "Angles") || endsWith(s, "Angle") ? 0
                : endsWith(s, "Force") || endsWith(s, "Forces") ? 1
                : endsWith(s, "Moment") || endsWith(s, "Moments") ? 2
                : endsWith(s, "Power") || endsWith(s, "Powers") ? 3 : -1;
        if (k >= 0) {
          kind[i] = k;
          ++found;
        }
      }
      if (found)
        notes_.push_back(format("no POINT:ANGLES/FORCES/... lists; %d points named like Vicon model "
                                "outputs (...Angles, ...Force, ...Moment, ...Power) were kept apart as model outputs",
                                found));
    }
  }
  finalizeLabels(labels, notes_, "point");

  std::vector<std::size_t> markerIdx, modelIdx;
  for (std::size_t i = 0; i < points; ++i) (kind[i] < 0 ? markerIdx : modelIdx).push_back(i);
  if (markerIdx.empty())
    return failWith("no-markers",
                    format("all %zu points of the C3D file are model outputs (angles, forces, ...); no markers",
                           points),
                    2);
  Trial& trial = rec.trial;
  const std::size_t nm = markerIdx.size(), no = modelIdx.size();
  trial.frames = static_cast<int>(frames_);
  trial.markers = static_cast<int>(nm);
  for (auto i : markerIdx) trial.labels.push_back(labels[i]);
  Trial& mo = rec.modelOutputs;
  mo.frames = no ? static_cast<int>(frames_) : 0;
  mo.markers = static_cast<int>(no);
  mo.rateHz = rate_;
  mo.firstFrame = trial.firstFrame;
  for (auto i : modelIdx) {
    mo.labels.push_back(labels[i]);
    rec.modelOutputKinds.push_back(kKindNames[kind[i]]);
  }
  // destination of each point: marker column or model column
  dest_.assign(points, 0);
  for (std::size_t j = 0; j < nm; ++j) dest_[markerIdx[j]] = static_cast<std::int64_t>(j);
  for (std::size_t j = 0; j < no; ++j) dest_[modelIdx[j]] = -1 - static_cast<std::int64_t>(j);
  return true;
}

// ---- step: data ----------------------------------------------------------------------------
// One kernel per processor and storage (and with or without the per-sample residual and camera
// mask), so the inner loop has no branch on the file's encoding. Frame f of the file goes to
// row f of trial.xyz (markers) and modelOutputs.xyz; a sample is valid when its residual word is
// >= 0 and its coordinates are finite (c3d.org: a negative residual marks an invalid point).
template <Proc P, bool Float, bool Extras>
void C3dReader::decodeFrames(const std::uint8_t* fp, std::size_t f0, std::size_t count, Recording& rec) {
  const std::size_t points = points_;
  const std::size_t nm = static_cast<std::size_t>(rec.trial.markers);
  const std::size_t no = static_cast<std::size_t>(rec.modelOutputs.markers);
  const double absScale = st_.absScale, factor = factor_;
  const std::int64_t* dest = dest_.data();
  int* missing = rec.missingPerMarker.data();
  std::size_t invalid = 0, nonFinite = 0;
  for (std::size_t k = 0; k < count; ++k, fp += stride_) {
    const std::size_t f = f0 + k;
    double* mrow = rec.trial.xyz.data() + f * nm * 3;
    float* rrow = Extras ? rec.residual.data() + f * nm : nullptr;
    std::uint8_t* crow = Extras ? rec.cameraMask.data() + f * nm : nullptr;
    double* orow = no ? rec.modelOutputs.xyz.data() + f * no * 3 : nullptr;
    for (std::size_t i = 0; i < points; ++i) {
      double x, y, z;
      int r;
      if (Float) {
        const std::uint8_t* q = fp + i * 16;
        x = c3d::readFloat(q, P);
        y = c3d::readFloat(q + 4, P);
        z = c3d::readFloat(q + 8, P);
        double rw = c3d::readFloat(q + 12, P);
        // the residual word of float storage is an integer stored as a float: cast first
        r = !(rw == rw) ? -1 : rw >= 2147483647.0 ? 2147483647 : rw <= -2147483647.0 ? -1 : static_cast<int>(rw);
      } else {
        const std::uint8_t* q = fp + i * 8;
        x = c3d::readI16(q, P) * absScale;
        y = c3d::readI16(q + 2, P) * absScale;
        z = c3d::readI16(q + 4, P) * absScale;
        r = c3d::readI16(q + 6, P);
      }
      const std::int64_t dst = dest[i];
      bool valid = r >= 0;
      if (!valid) {
        ++invalid;
      } else if (!std::isfinite(x) || !std::isfinite(y) || !std::isfinite(z)) {
        ++nonFinite;
        valid = false;
      }
      if (dst >= 0) {
        double* out = mrow + dst * 3;
        if (valid) {
          out[0] = x * factor;
          out[1] = y * factor;
          out[2] = z * factor;
          // still finite: |float| x 1000, or 32768 x |float scale| x 1000, is far below DBL_MAX
          if (Extras) {
            rrow[dst] = static_cast<float>((r & 0xff) * absScale * factor);
            crow[dst] = static_cast<std::uint8_t>((r >> 8) & 0xff);
          }
        } else {
          ++missing[dst];
          out[0] = out[1] = out[2] = kNaN;
          if (Extras) {
            rrow[dst] = -1.0f;
            crow[dst] = 0;
          }
        }
      } else {
        double* out = orow + (-1 - dst) * 3;
        if (valid) {
          out[0] = x;
          out[1] = y;
          out[2] = z;
        } else {
          out[0] = out[1] = out[2] = kNaN;
        }
      }
    }
  }
  invalid_ += invalid;
  nonFinite_ += nonFinite;
}

void C3dReader::readData(Recording& rec) {
  const std::size_t frames = frames_;
  const std::size_t nm = static_cast<std::size_t>(rec.trial.markers);
  const std::size_t no = static_cast<std::size_t>(rec.modelOutputs.markers);
  const bool extras = options_.sampleExtras;
  // Every element is written by the kernel; the allocation is the trial's final storage.
  allocateForOverwrite(rec.trial.xyz, frames * nm * 3);
  if (extras) {
    allocateForOverwrite(rec.residual, frames * nm);
    allocateForOverwrite(rec.cameraMask, frames * nm);
  }
  if (no) allocateForOverwrite(rec.modelOutputs.xyz, frames * no * 3);
  rec.missingPerMarker.assign(nm, 0);

  using Kernel = void (C3dReader::*)(const std::uint8_t*, std::size_t, std::size_t, Recording&);
  Kernel kernel;
  {
    const int e = (d_.proc == Proc::Intel ? 0 : d_.proc == Proc::Dec ? 1 : 2) * 4 + (st_.isFloat ? 2 : 0) + (extras ? 1 : 0);
    static const Kernel kKernels[12] = {
        &C3dReader::decodeFrames<Proc::Intel, false, false>, &C3dReader::decodeFrames<Proc::Intel, false, true>,
        &C3dReader::decodeFrames<Proc::Intel, true, false>,  &C3dReader::decodeFrames<Proc::Intel, true, true>,
        &C3dReader::decodeFrames<Proc::Dec, false, false>,   &C3dReader::decodeFrames<Proc::Dec, false, true>,
        &C3dReader::decodeFrames<Proc::Dec, true, false>,    &C3dReader::decodeFrames<Proc::Dec, true, true>,
        &C3dReader::decodeFrames<Proc::Mips, false, false>,  &C3dReader::decodeFrames<Proc::Mips, false, true>,
        &C3dReader::decodeFrames<Proc::Mips, true, false>,   &C3dReader::decodeFrames<Proc::Mips, true, true>};
    kernel = kKernels[e];
  }
  // Runs of frames end at each progress report (about 100 per read) and, with a source, when the
  // window is full.
  const std::size_t progressStep = frames / 100 + 1;
  const std::size_t windowFrames = std::max<std::size_t>(1, std::max<std::size_t>(options_.windowBytes, 1) / stride_);
  std::vector<std::uint8_t> window;
  if (source_) window.resize(std::min(frames, windowFrames) * stride_);
  std::size_t f = 0;
  while (f < frames) {
    if (progress_ && f % progressStep == 0) progress_(static_cast<double>(f) / static_cast<double>(frames));
    std::size_t end = std::min(frames, (f / progressStep + 1) * progressStep);
    const std::uint8_t* fp;
    if (source_) {
      end = std::min(end, f + windowFrames);
      source_->copy(st_.dataOff + f * stride_, (end - f) * stride_, window.data());
      fp = window.data();
    } else {
      fp = b_ + st_.dataOff + f * stride_;
    }
    (this->*kernel)(fp, f, end - f, rec);
    f = end;
  }
  rec.invalidSamples = invalid_;
  rec.nonFiniteSamples = nonFinite_;
  if (nonFinite_)
    notes_.push_back(format("%zu samples have non-finite coordinates with an ordinary residual; read as missing",
                            nonFinite_));
  if (invalid_ == frames * points_ && frames > 0)
    notes_.push_back("every sample has a negative residual (invalid): the trial holds no visible marker");
}

// ---- step: analog (only counted; its size fixes the frame stride) --------------------------
void C3dReader::readAnalog(Recording& rec) {
  const std::size_t hdrAnalogSamples = hdr_.analogSamples, hdrAnalogPerFrame = hdr_.analogPerFrame;
  double au = 0;
  std::size_t hdrChannels = hdrAnalogSamples > 0 ? hdrAnalogPerFrame / hdrAnalogSamples : 0;
  if (getCount(params_.find("ANALOG", "USED"), au)) {
    rec.analogChannels = static_cast<int>(au);
    if (hdrAnalogSamples > 0 && static_cast<std::size_t>(au) * hdrAnalogSamples != hdrAnalogPerFrame)
      notes_.push_back(format("ANALOG:USED %d x %zu samples per frame differs from the header's %zu "
                              "analog values per frame; the header's sized the frames",
                              rec.analogChannels, hdrAnalogSamples, hdrAnalogPerFrame));
  } else if (hdrChannels > 0) {
    rec.analogChannels = static_cast<int>(hdrChannels);
  } else {
    rec.analogChannels = static_cast<int>(getLabelList("ANALOG", 65535).size());
  }
  double ar = 0;
  if (getNumber(params_.find("ANALOG", "RATE"), 0, ar) && ar > 0)
    rec.analogRateHz = ar;
  else if (rec.analogChannels > 0)
    rec.analogRateHz = rate_ * static_cast<double>(hdrAnalogSamples);
}

// ---- step: events (EVENT group, else the header's event block) -----------------------------
void C3dReader::readEvents(Recording& rec) {
  const double rate = rate_;
  const Param* pt = params_.find("EVENT", "TIMES");
  double evUsed = 0;
  bool hasEvUsed = getCount(params_.find("EVENT", "USED"), evUsed);
  if (pt && pt->type == 4) {
    bool pairs = pt->ndims >= 2 && pt->dims[0] == 2;
    std::size_t nTimes = pairs ? pt->count / 2 : pt->count;
    std::size_t nEv = hasEvUsed ? std::min(nTimes, static_cast<std::size_t>(evUsed)) : nTimes;
    auto evLabels = getStrings(params_.find("EVENT", "LABELS"), nEv);
    auto evContexts = getStrings(params_.find("EVENT", "CONTEXTS"), nEv);
    for (std::size_t e = 0; e < nEv; ++e) {
      double t = 0, mins = 0, secs = 0;
      if (pairs) {
        getNumber(pt, 2 * e, mins);
        getNumber(pt, 2 * e + 1, secs);
        t = 60.0 * mins + secs;
      } else {
        getNumber(pt, e, t);
      }
      if (!std::isfinite(t)) continue;
      Event ev;
      ev.label = e < evLabels.size() ? evLabels[e] : std::string();
      ev.context = e < evContexts.size() ? evContexts[e] : std::string();
      ev.timeS = t;
      ev.frame = eventFrame(t, rate);
      rec.events.push_back(std::move(ev));
    }
  } else if (hasEvUsed && evUsed > 0) {
    notes_.push_back(format("EVENT:USED is %.15g but there is no EVENT:TIMES; those events are ignored", evUsed));
  }
  if (rec.events.empty()) {
    // header event block: word 150 key 0x3039 (4-char labels), word 151 count, times as floats
    // at words 153-188, display flags at bytes 376-393, 4-char labels at words 199-234
    std::size_t nh = d_.u16(300);
    bool hasLabels = d_.u16(298) == 0x3039;
    if (nh > 18) nh = 0;
    for (std::size_t e = 0; e < nh; ++e) {
      double t = d_.f32(304 + 4 * e);
      if (!std::isfinite(t)) continue;
      Event ev;
      if (hasLabels) ev.label = cleanText(std::string_view(reinterpret_cast<const char*>(b_ + 396 + 4 * e), 4));
      ev.timeS = t;
      ev.frame = eventFrame(t, rate);
      rec.events.push_back(std::move(ev));
    }
  }
}

ReadOutcome C3dReader::read() {
  if (!readHeader()) return std::move(failure_);
  readParameters();
  Recording rec;
  rec.format = "c3d";
  if (!readStorage()) return std::move(failure_);
  readPointCount();
  claimFrames();
  if (!readFrameCount()) return std::move(failure_);
  readTiming(rec.trial);
  readUnits(rec);
  if (!readLabels(rec)) return std::move(failure_);
  readData(rec);
  readAnalog(rec);
  readEvents(rec);
  collectSubjects(rec.trial.labels, rec.subjects);
  collectSubjects(rec.modelOutputs.labels, rec.subjects);
  rec.notes = std::move(notes_);
  if (progress_) progress_(1.0);
  ReadOutcome out;
  out.ok = true;
  out.recording = std::move(rec);
  return out;
}

void C3dReader::layout(c3d::Layout& out) {
  out.proc = d_.proc;
  out.paramBlock = hdr_.paramBlock;
  out.paramStart = pstart_;
  out.paramEnd = pend_;
  out.records = std::move(params_.list);
  out.headerPoints = hdr_.points;
  out.analogPerFrame = hdr_.analogPerFrame;
  out.points = points_;
  out.frames = frames_;
  out.isFloat = st_.isFloat;
  out.absScale = st_.absScale;
  out.word = st_.word;
  out.dataOff = st_.dataOff;
  out.stride = stride_;
}

}  // namespace

ReadOutcome c3d::readWithLayout(const std::uint8_t* bytes, std::size_t size, c3d::Layout& layout) {
  return readers_detail::guardedRead("the C3D file", [&]() -> ReadOutcome {
    if (!bytes && size) return fail("invalid-input", "null byte pointer", 0);
    const ProgressFn noProgress;
    const ReadOptions options;
    C3dReader reader(bytes, size, noProgress, options);
    ReadOutcome out = reader.read();
    if (out.ok) reader.layout(layout);
    return out;
  });
}

ReadOutcome readC3d(const std::uint8_t* bytes, std::size_t size, const ProgressFn& progress) {
  return readC3d(bytes, size, progress, ReadOptions{});
}

ReadOutcome readC3d(const std::uint8_t* bytes, std::size_t size, const ProgressFn& progress,
                    const ReadOptions& options) {
  return readers_detail::guardedRead("the C3D file", [&]() -> ReadOutcome {
    if (!bytes && size) return fail("invalid-input", "null byte pointer", 0);
    C3dReader reader(bytes, size, progress, options);
    return reader.read();
  });
}

ReadOutcome readC3d(const ByteSource& source, const ProgressFn& progress, const ReadOptions& options) {
  return readers_detail::guardedRead("the C3D file", [&]() -> ReadOutcome {
    C3dReader reader(source, progress, options);
    return reader.read();
  });
}

}  // namespace jointfit
