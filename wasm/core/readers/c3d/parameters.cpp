// The parameter section's walk and writer (see parameters.h for the record layout).
#include "readers/c3d/parameters.h"

#include <algorithm>
#include <cstdlib>
#include <map>

#include "readers/reader_util.h"

namespace jointfit {
namespace c3d {

using readers_detail::cleanText;
using readers_detail::format;

namespace {

/// A parameter's type, dimensions and data inside [q, recordEnd): false when they do not fit.
bool parseLayout(const std::uint8_t* b, std::size_t q, std::size_t recordEnd, ParameterRecord& prm) {
  if (q + 2 > recordEnd) return false;
  prm.type = static_cast<std::int8_t>(b[q]);
  std::size_t ndims = b[q + 1];
  if (!((prm.type == -1 || prm.type == 1 || prm.type == 2 || prm.type == 4) && ndims <= 7 &&
        q + 2 + ndims <= recordEnd))
    return false;
  std::size_t count = 1;
  for (std::size_t k = 0; k < ndims; ++k) {
    int dim = b[q + 2 + k];
    prm.dims[k] = dim;
    prm.ndims = static_cast<int>(k + 1);
    count *= static_cast<std::size_t>(dim);  // <= 255^7, no overflow in 64 bits
  }
  std::size_t bytes = count * static_cast<std::size_t>(prm.type < 0 ? 1 : prm.type);
  prm.dataOff = q + 2 + ndims;
  prm.count = count;
  return bytes <= recordEnd - prm.dataOff;
}

}  // namespace

std::vector<ParameterRecord> walkParameters(const std::uint8_t* b, std::size_t start, std::size_t end,
                                            Processor proc, std::vector<std::string>& notes) {
  std::vector<ParameterRecord> out;
  std::map<int, std::string> groups;
  std::size_t pos = start + 4;
  std::size_t records = 0;
  const std::size_t maxRecords = (end - start) / 4 + 1;  // each record takes >= 5 bytes
  while (pos + 2 <= end && records++ < maxRecords) {
    int nameLen = static_cast<std::int8_t>(b[pos]);
    int id = static_cast<std::int8_t>(b[pos + 1]);
    if (nameLen == 0) break;  // normal end of the parameter section
    std::size_t len = static_cast<std::size_t>(nameLen < 0 ? -nameLen : nameLen);
    if (pos + 2 + len + 2 > end) {
      notes.push_back(format("parameter record at byte %zu runs past the parameter section; "
                             "stopped reading parameters there",
                             pos));
      break;
    }
    ParameterRecord r;
    r.pos = pos;
    r.nameLength = nameLen;
    r.id = id;
    r.name = cleanText(std::string_view(reinterpret_cast<const char*>(b + pos + 2), len), 64);
    for (auto& c : r.name) c = static_cast<char>(c >= 'a' && c <= 'z' ? c - 'a' + 'A' : c);
    r.offPos = pos + 2 + len;
    r.next = readI16(b + r.offPos, proc);
    const int next = r.next;
    r.end = next > 0 ? std::min(end, r.offPos + static_cast<std::size_t>(next)) : end;
    if (id < 0) {
      groups[-id] = r.name;
    } else if (id > 0) {
      r.wellFormed = parseLayout(b, r.offPos + 2, r.end, r);
      if (!r.wellFormed)
        notes.push_back(format("parameter %s at byte %zu is malformed (type or size past its "
                               "record); ignored",
                               r.name.c_str(), pos));
    }
    const std::size_t offPos = r.offPos;
    out.push_back(std::move(r));
    if (next <= 0) {
      if (next < 0)
        notes.push_back(format("parameter record '%s' at byte %zu has next-offset %d; stopped "
                               "reading parameters there (the ones before it are used)",
                               out.back().name.c_str(), pos, next));
      break;
    }
    std::size_t nextPos = offPos + static_cast<std::size_t>(next);
    if (nextPos >= end) break;
    pos = nextPos;
  }
  for (auto& p : out) {
    if (!p.isParameter()) continue;
    auto it = groups.find(p.id);
    p.group = it != groups.end() ? it->second : format("GROUP%d", p.id);
  }
  return out;
}

std::size_t recordBodyLength(const std::uint8_t* b, const ParameterRecord& r, std::size_t sectionEnd) {
  const std::size_t from = r.offPos + 2;
  if (r.next >= 2 && r.offPos + static_cast<std::size_t>(r.next) <= sectionEnd)
    return static_cast<std::size_t>(r.next) - 2;
  if (r.next == 1 || from > sectionEnd) return 0;  // an offset inside its own offset word
  // The last record (offset <= 0, or pointing past the section): its structure.
  const std::uint8_t* p = b + from;
  const std::size_t avail = sectionEnd - from;
  std::size_t i = 0;
  if (!r.isGroup()) {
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

// ---- writing ---------------------------------------------------------------------------------

void ParameterWriter::group(int id, const std::string& name) {
  bytes.push_back(static_cast<std::uint8_t>(name.size()));
  bytes.push_back(static_cast<std::uint8_t>(-id));
  bytes.insert(bytes.end(), name.begin(), name.end());
  std::size_t offPos = bytes.size();
  appendU16(bytes, 0, proc_);
  bytes.push_back(0);  // description length
  patchNext(offPos);
}

void ParameterWriter::ints(int group, const std::string& name, const std::vector<int>& values, bool scalar) {
  begin(group, name, 2, scalar ? std::vector<int>{} : std::vector<int>{static_cast<int>(values.size())});
  for (int v : values) appendU16(bytes, static_cast<unsigned>(v) & 0xffff, proc_);
  end();
}

void ParameterWriter::floats(int group, const std::string& name, const std::vector<double>& values, bool scalar) {
  begin(group, name, 4, scalar ? std::vector<int>{} : std::vector<int>{static_cast<int>(values.size())});
  for (double v : values) appendFloat(bytes, v, proc_);
  end();
}

void ParameterWriter::chars(int group, const std::string& name, const std::vector<std::string>& rows, bool matrix) {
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

void ParameterWriter::record(std::int8_t nameLength, std::int8_t id, std::string_view name,
                             const std::vector<std::uint8_t>& body) {
  bytes.push_back(static_cast<std::uint8_t>(nameLength));
  bytes.push_back(static_cast<std::uint8_t>(id));
  bytes.insert(bytes.end(), name.begin(), name.end());
  std::size_t offPos = bytes.size();
  appendU16(bytes, 0, proc_);
  bytes.insert(bytes.end(), body.begin(), body.end());
  patchNext(offPos);
}

void ParameterWriter::finish() {
  if (lastOffPos_ != std::string::npos) {
    bytes[lastOffPos_] = 0;
    bytes[lastOffPos_ + 1] = 0;
  }
}

void ParameterWriter::begin(int id, const std::string& name, int type, const std::vector<int>& dims) {
  bytes.push_back(static_cast<std::uint8_t>(name.size()));
  bytes.push_back(static_cast<std::uint8_t>(id));
  bytes.insert(bytes.end(), name.begin(), name.end());
  curOffPos_ = bytes.size();
  appendU16(bytes, 0, proc_);
  bytes.push_back(static_cast<std::uint8_t>(static_cast<std::int8_t>(type)));
  bytes.push_back(static_cast<std::uint8_t>(dims.size()));
  for (int d : dims) bytes.push_back(static_cast<std::uint8_t>(d));
}

void ParameterWriter::end() {
  bytes.push_back(0);  // description length
  patchNext(curOffPos_);
}

void ParameterWriter::patchNext(std::size_t offPos) {
  writeU16(bytes.data() + offPos, static_cast<unsigned>(bytes.size() - offPos), proc_);
  lastOffPos_ = offPos;
}

}  // namespace c3d
}  // namespace jointfit
