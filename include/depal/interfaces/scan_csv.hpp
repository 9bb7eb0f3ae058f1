#pragma once
// SCAN.csv: header `angle_deg,range_mm`, one beam per line; angle in the scanner's plane from its
// x axis toward its y axis (degrees); range in mm. An empty field, `nan` or a range <= 0 means no
// return. Any malformed line throws InputError naming the file and line.

#include <iosfwd>
#include <string>

#include "depal/geometry/scan.hpp"

namespace depal::io {

/// Parses SCAN.csv text; `name` is used in error messages.
PolarScan parse_scan_csv(std::istream& in, const std::string& name);
PolarScan read_scan_csv(const std::string& path);

void write_scan_csv(std::ostream& out, const PolarScan& scan);
/// Writes atomically (temporary file, then rename) so a crash never leaves half a file.
void write_scan_csv(const std::string& path, const PolarScan& scan);

}  // namespace depal::io
