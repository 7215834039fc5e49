// The C3D parameter section (c3d.org "The C3D File Format User Guide", 2008: "The parameter
// section"), read and written in one place. A record is: int8 name length (negative = locked;
// 0 ends the section), int8 group id (negative = a group, positive = a parameter of that group),
// the name, an int16 offset to the next record (counted from the offset word itself), then for a
// parameter: int8 type (-1 char, 1 byte, 2 int16, 4 float), uint8 number of dimensions, the
// dimensions (uint8 each), the data, and a description (uint8 length, then its bytes).
//
// walkParameters is the only parse of the section: the reader looks parameters up in the records
// it yields, and the append path rewrites those same records, so the two always agree on which
// records a file holds and where each one's bytes are.
#pragma once
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "readers/c3d/format.h"

namespace jointfit {
namespace c3d {

/// One record of the parameter section, where the walk found it.
struct ParameterRecord {
  std::size_t pos = 0;     ///< byte of the name-length byte
  int nameLength = 0;      ///< as stored (negative: locked); the name has |nameLength| bytes
  int id = 0;              ///< as stored: negative = the group -id, positive = a parameter of group id
  std::string name;        ///< cleaned, upper case
  std::string group;       ///< a parameter's group name (GROUPn when the group has no record)
  std::size_t offPos = 0;  ///< byte of the next-offset word
  int next = 0;            ///< the next-offset, signed (<= 0 ends the walk)
  std::size_t end = 0;     ///< end of the record's bytes as far as the walk bounds it

  // A parameter's layout; `wellFormed` false when its type or size runs past its record.
  bool wellFormed = false;
  int type = 0;  ///< -1 char, 1 byte, 2 int16, 4 float
  int ndims = 0;
  int dims[7] = {0, 0, 0, 0, 0, 0, 0};  ///< at most 7 dimensions (checked)
  std::size_t dataOff = 0;
  std::size_t count = 0;  ///< number of elements (product of dims)

  bool isGroup() const { return id < 0; }
  bool isParameter() const { return id > 0; }
};

/// The records of the section [start, end) of `b` (start: the section's 4-byte header), in
/// file order. The walk only moves forward and stops at a name length of 0, at a record that runs
/// past `end`, at a zero, negative or out-of-section next-offset. Notes (a record past the
/// section, a malformed parameter, a negative next-offset) are appended to `notes`.
std::vector<ParameterRecord> walkParameters(const std::uint8_t* b, std::size_t start, std::size_t end,
                                            Processor proc, std::vector<std::string>& notes);

/// Bytes after the next-offset word that belong to `r` (a parameter's type, dimensions, data
/// and description; a group's description): up to the next record when the offset points
/// inside the section, else as long as the record's structure says. 0 when neither tells.
std::size_t recordBodyLength(const std::uint8_t* b, const ParameterRecord& r, std::size_t sectionEnd);

/// Builds a parameter section (the records after the section's 4-byte header) in a
/// processor's byte order. Each record's next-offset points at the following one; finish()
/// gives the last an offset of 0.
class ParameterWriter {
 public:
  explicit ParameterWriter(Processor proc) : proc_(proc) {}
  std::vector<std::uint8_t> bytes;

  void group(int id, const std::string& name);
  void ints(int group, const std::string& name, const std::vector<int>& values, bool scalar);
  void floats(int group, const std::string& name, const std::vector<double>& values, bool scalar);
  /// One string (matrix false), or rows padded to the widest (at most 255 characters).
  void chars(int group, const std::string& name, const std::vector<std::string>& rows, bool matrix);
  /// A record as stored: the name-length and id bytes, the name, then `body` (what follows
  /// the next-offset word).
  void record(std::int8_t nameLength, std::int8_t id, std::string_view name, const std::vector<std::uint8_t>& body);
  void finish();

 private:
  Processor proc_;
  std::size_t curOffPos_ = 0, lastOffPos_ = std::string::npos;

  void begin(int id, const std::string& name, int type, const std::vector<int>& dims);
  void end();
  void patchNext(std::size_t offPos);
};

}  // namespace c3d
}  // namespace jointfit
