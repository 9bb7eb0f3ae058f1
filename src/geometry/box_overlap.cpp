#include "depal/geometry/box_overlap.hpp"

#include <cmath>
#include <limits>

namespace depal {

namespace {

/// Half extent of a box's projection onto the unit axis `n`.
double projected_radius(const Mat3& R, const Vec3& half, const Vec3& n) {
  return half.x() * std::abs(R.col(0).dot(n)) + half.y() * std::abs(R.col(1).dot(n)) +
         half.z() * std::abs(R.col(2).dot(n));
}

}  // namespace

double sat_separation(const OrientedBox& a, const OrientedBox& b) {
  const Mat3 Ra = a.T_world_box.linear();
  const Mat3 Rb = b.T_world_box.linear();
  const Vec3 ha = a.half(), hb = b.half();
  const Vec3 d = b.centre() - a.centre();
  double best = -std::numeric_limits<double>::infinity();
  auto test = [&](const Vec3& axis) {
    const double len = axis.norm();
    if (len < 1e-9) return;  // parallel edges: the face axes already cover this direction
    const Vec3 n = axis / len;
    const double sep =
        std::abs(d.dot(n)) - projected_radius(Ra, ha, n) - projected_radius(Rb, hb, n);
    best = std::max(best, sep);
  };
  for (int i = 0; i < 3; ++i) {
    test(Ra.col(i));
    test(Rb.col(i));
  }
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) test(Ra.col(i).cross(Rb.col(j)));
  return best;
}

}  // namespace depal
