#include "depal/interfaces/scan_csv.hpp"

#include <cmath>
#include <cstdio>
#include <istream>
#include <sstream>

#include "depal/interfaces/csv.hpp"
#include "depal/interfaces/error.hpp"
#include "depal/interfaces/text.hpp"

namespace depal::io {

namespace {

bool is_nan_word(std::string_view s) {
  return s == "nan" || s == "NaN" || s == "NAN";
}

}  // namespace

PolarScan parse_scan_csv(std::istream& in, const std::string& name) {
  PolarScan scan;
  for_each_csv_record(in, name, "angle_deg,range_mm", [&](int line_no, const auto& fields) {
    const auto angle = parse_double(fields[0]);
    if (!angle || !std::isfinite(*angle))
      throw InputError(name, line_no, "bad angle_deg '" + std::string(trim(fields[0])) + "'");
    Beam b;
    b.angle_rad = deg2rad(*angle);
    const std::string_view rf = trim(fields[1]);
    if (!rf.empty() && !is_nan_word(rf)) {
      const auto range = parse_double(rf);
      if (!range || std::isinf(*range))
        throw InputError(name, line_no, "bad range_mm '" + std::string(rf) + "'");
      if (*range > 0.0) b.range_mm = *range;
    }
    if (!scan.beams.empty() && b.angle_rad <= scan.beams.back().angle_rad)
      throw InputError(name, line_no, "angles must increase strictly");
    scan.beams.push_back(b);
  });
  return scan;
}

PolarScan read_scan_csv(const std::string& path) {
  std::istringstream in(read_file(path));
  return parse_scan_csv(in, path);
}

void write_scan_csv(std::ostream& out, const PolarScan& scan) {
  out << "angle_deg,range_mm\n";
  char buf[64];
  for (const Beam& b : scan.beams) {
    const int n =
        b.valid() ? std::snprintf(buf, sizeof buf, "%.6g,%.6g\n", rad2deg(b.angle_rad), b.range_mm)
                  : std::snprintf(buf, sizeof buf, "%.6g,\n", rad2deg(b.angle_rad));
    out.write(buf, n);
  }
}

void write_scan_csv(const std::string& path, const PolarScan& scan) {
  std::ostringstream ss;
  write_scan_csv(ss, scan);
  write_file_atomic(path, ss.str());
}

}  // namespace depal::io
