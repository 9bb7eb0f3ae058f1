#pragma once
// PAIRS.csv: calibration point pairs. Header `sx_mm,sy_mm,sz_mm,tx_mm,ty_mm,tz_mm`, then one pair
// per line: the same physical point in the sensor frame (s*) and in the tool frame (t*), mm.
// Blank lines are skipped; any malformed line throws InputError naming the file and line.

#include <iosfwd>
#include <string>
#include <vector>

#include "depal/geometry/types.hpp"

namespace depal::io {

struct PointPairs {
  std::vector<Vec3> p_sensor;
  std::vector<Vec3> p_tool;
  std::vector<int> line;  ///< source line of each pair (for messages)
};

PointPairs parse_pairs_csv(std::istream& in, const std::string& name);
PointPairs read_pairs_csv(const std::string& path);

void write_pairs_csv(std::ostream& out, const PointPairs& pairs);
void write_pairs_csv(const std::string& path, const PointPairs& pairs);

}  // namespace depal::io
