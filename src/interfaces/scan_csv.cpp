#include "depal/interfaces/scan_csv.hpp"

#include <cmath>
#include <cstdio>
#include <istream>
#include <optional>
#include <sstream>

#include "depal/interfaces/csv.hpp"
#include "depal/interfaces/error.hpp"
#include "depal/interfaces/text.hpp"

namespace depal::io {

namespace {

bool is_nan_word(std::string_view s) {
  return s == "nan" || s == "NaN" || s == "NAN";
}

// The degrees text of a beam's angle: 6 significant digits as a rule, more when that would not read
// back strictly between the previous beam (as written) and the next one, and, when rad2deg merged
// beams a few ulps apart, the next double above the previous beam: a written scan stays readable.
std::string angle_text(double angle_rad, std::optional<double> prev_deg, double next_rad) {
  const auto reads = [](const char* text) { return deg2rad(parse_double(text).value_or(NAN)); };
  const double prev_rad = prev_deg ? deg2rad(*prev_deg) : -HUGE_VAL;
  char buf[40];
  for (int digits = 6; digits <= 17; ++digits) {
    std::snprintf(buf, sizeof buf, "%.*g", digits, rad2deg(angle_rad));
    const double r = reads(buf);
    if (r > prev_rad && r < next_rad) return buf;
  }
  if (prev_deg && !(reads(buf) > prev_rad)) {
    double deg = *prev_deg;
    do deg = std::nextafter(deg, HUGE_VAL);
    while (deg2rad(deg) <= prev_rad && std::isfinite(deg));
    std::snprintf(buf, sizeof buf, "%.17g", deg);
  }
  return buf;
}

}  // namespace

PolarScan parse_scan_csv(std::istream& in, const std::string& name) {
  PolarScan scan;
  for_each_csv_record(in, name, "angle_deg,range_mm", [&](int line_no, const auto& fields) {
    const auto angle = parse_double(fields[0]);
    if (!angle || !std::isfinite(*angle) || !std::isfinite(deg2rad(*angle)))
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
  char range[40];
  std::optional<double> prev_deg;
  for (size_t i = 0; i < scan.beams.size(); ++i) {
    const Beam& b = scan.beams[i];
    const double next_rad = i + 1 < scan.beams.size() ? scan.beams[i + 1].angle_rad : HUGE_VAL;
    const std::string angle = angle_text(b.angle_rad, prev_deg, next_rad);
    prev_deg = parse_double(angle);
    out << angle << ',';
    if (b.valid()) {
      std::snprintf(range, sizeof range, "%.6g", b.range_mm);
      out << range;
    }
    out << '\n';
  }
}

void write_scan_csv(const std::string& path, const PolarScan& scan) {
  std::ostringstream ss;
  write_scan_csv(ss, scan);
  write_file_atomic(path, ss.str());
}

}  // namespace depal::io
