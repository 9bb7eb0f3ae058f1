#pragma once
// PCD (Point Cloud Library) files, versions 0.6 and 0.7: DATA ascii, binary and binary_compressed
// (LZF), any field order, any TYPE/SIZE/COUNT, organized clouds. Files are in metres; depal's
// OrganizedCloud is in mm (the conversion happens here). Every malformed, truncated, inconsistent
// or unsupported file gives an InputError naming the file, the header line when relevant, and
// what is wrong; the parser never reads outside the buffer it is given.

#include <array>
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "depal/geometry/scan.hpp"

namespace depal::io {

enum class PcdEncoding { ascii, binary, binary_compressed };

/// One FIELDS entry. type: 'F' (float, size 4 or 8), 'U' (unsigned, 1/2/4/8), 'I' (signed,
/// 1/2/4/8).
struct PcdField {
  std::string name;
  int size = 4;
  char type = 'F';
  int count = 1;
  std::size_t offset = 0;  ///< byte offset of the field inside one point record
  std::size_t bytes() const {
    return static_cast<std::size_t>(size) * static_cast<std::size_t>(count);
  }
};

struct PcdHeader {
  std::string version = "0.7";
  std::vector<PcdField> fields;
  int width = 0;
  int height = 1;
  /// VIEWPOINT tx ty tz qw qx qy qz (sensor pose in the cloud's frame, metres); kept, not applied.
  std::array<double, 7> viewpoint{0, 0, 0, 1, 0, 0, 0};
  std::size_t points = 0;
  PcdEncoding encoding = PcdEncoding::binary;

  std::size_t point_step() const;  ///< bytes of one packed point record (sum of field bytes)
  /// Index of the field with this name, or -1.
  int find(std::string_view name) const;
};

/// A PCD file's content without interpretation: point records packed row-major (point i occupies
/// data[i * point_step, (i + 1) * point_step)), fields at their offsets, host (little-endian)
/// order.
struct PcdCloud {
  PcdHeader header;
  std::vector<std::uint8_t> data;

  /// Element `element` of field `field` of point `point`, converted to double.
  double value(std::size_t point, int field, int element = 0) const;
};

/// Parses a whole PCD file held in memory; `name` is used in error messages.
PcdCloud parse_pcd_raw(std::string_view bytes, const std::string& name);
/// Parses and converts: x, y, z (any numeric type) to mm, a point with a non-finite coordinate
/// becomes all-NaN; `label` (integer type, COUNT 1) when present. Other fields are ignored.
OrganizedCloud parse_pcd(std::string_view bytes, const std::string& name);
OrganizedCloud read_pcd(const std::string& path);
PcdCloud read_pcd_raw(const std::string& path);

/// The OrganizedCloud as PCD v0.7: FIELDS x y z (F4, metres) [label (U4)].
PcdCloud to_pcd(const OrganizedCloud& cloud);
/// Serialises a raw cloud in the given encoding (header.encoding is ignored). ascii writes floats
/// with enough digits to read back the same bits (NaN as "nan").
std::string format_pcd(const PcdCloud& cloud, PcdEncoding encoding);
void write_pcd(const std::string& path, const OrganizedCloud& cloud,
               PcdEncoding encoding = PcdEncoding::binary);
void write_pcd_raw(const std::string& path, const PcdCloud& cloud, PcdEncoding encoding);

}  // namespace depal::io
