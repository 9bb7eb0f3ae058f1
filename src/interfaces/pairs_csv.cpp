#include "depal/interfaces/pairs_csv.hpp"

#include <cmath>
#include <cstdio>
#include <istream>
#include <sstream>

#include "depal/interfaces/csv.hpp"
#include "depal/interfaces/error.hpp"
#include "depal/interfaces/text.hpp"

namespace depal::io {

namespace {

constexpr const char* kHeader = "sx_mm,sy_mm,sz_mm,tx_mm,ty_mm,tz_mm";
constexpr const char* kFieldNames[6] = {"sx_mm", "sy_mm", "sz_mm", "tx_mm", "ty_mm", "tz_mm"};

}  // namespace

PointPairs parse_pairs_csv(std::istream& in, const std::string& name) {
  PointPairs pairs;
  for_each_csv_record(in, name, kHeader, [&](int line_no, const auto& fields) {
    double v[6];
    for (size_t k = 0; k < 6; ++k) {
      const auto d = parse_double(fields[k]);
      if (!d || !std::isfinite(*d))
        throw InputError(
            name, line_no,
            std::string("bad ") + kFieldNames[k] + " '" + std::string(trim(fields[k])) + "'");
      v[k] = *d;
    }
    pairs.p_sensor.emplace_back(v[0], v[1], v[2]);
    pairs.p_tool.emplace_back(v[3], v[4], v[5]);
    pairs.line.push_back(line_no);
  });
  return pairs;
}

PointPairs read_pairs_csv(const std::string& path) {
  std::istringstream in(read_file(path));
  return parse_pairs_csv(in, path);
}

void write_pairs_csv(std::ostream& out, const PointPairs& pairs) {
  out << kHeader << "\n";
  char buf[160];
  for (size_t i = 0; i < pairs.p_sensor.size(); ++i) {
    const Vec3& s = pairs.p_sensor[i];
    const Vec3& t = pairs.p_tool[i];
    const int n = std::snprintf(buf, sizeof buf, "%.10g,%.10g,%.10g,%.10g,%.10g,%.10g\n", s.x(),
                                s.y(), s.z(), t.x(), t.y(), t.z());
    out.write(buf, n);
  }
}

void write_pairs_csv(const std::string& path, const PointPairs& pairs) {
  std::ostringstream ss;
  write_pairs_csv(ss, pairs);
  write_file_atomic(path, ss.str());
}

}  // namespace depal::io
