#pragma once
// Sensor data containers shared by algorithms, simulation and file formats.

#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

#include "depal/geometry/types.hpp"

namespace depal {

/// One beam of a 2D line scanner, in the scanner's plane: angle from the sensor x axis toward its
/// y axis (radians), range in mm; NaN range = no return.
struct Beam {
  double angle_rad = 0.0;
  double range_mm = std::numeric_limits<double>::quiet_NaN();
  bool valid() const { return std::isfinite(range_mm) && range_mm > 0.0; }
  /// The beam's end point in the sensor frame (x, y in the scan plane).
  Vec2 point_sensor() const { return range_mm * Vec2(std::cos(angle_rad), std::sin(angle_rad)); }
};

/// A 2D scan: beams in increasing angle order.
struct PolarScan {
  std::vector<Beam> beams;
};

/// An organized (row-major, width x height) cloud in mm; invalid points are NaN.
/// For a linear sweep, a row is one scan line (column = beam index) and rows follow the motion.
struct OrganizedCloud {
  int width = 0;
  int height = 0;
  std::vector<Vec3> points_mm;       ///< size width * height, row-major
  std::vector<std::uint32_t> label;  ///< optional per-pixel label (empty when absent)

  const Vec3& at(int row, int col) const { return points_mm[static_cast<size_t>(row * width + col)]; }
  Vec3& at(int row, int col) { return points_mm[static_cast<size_t>(row * width + col)]; }
  static bool valid(const Vec3& p) { return std::isfinite(p.z()); }
};

}  // namespace depal
