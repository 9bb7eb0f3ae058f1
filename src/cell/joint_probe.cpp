#include "depal/cell/joint_probe.hpp"

#include <algorithm>
#include <cmath>

namespace depal::cell {

namespace {

/// Number of parts of length `part` that make `side` within the tolerance (0: none).
int parts(double side, double part, double tolerance) {
  const long n = std::lround(side / part);
  return n >= 1 && std::abs(side - static_cast<double>(n) * part) <= tolerance ? static_cast<int>(n)
                                                                               : 0;
}

void add_divisions(std::vector<double>& lines, double side, int n) {
  for (int t = 1; t < n; ++t) {
    const double at = -0.5 * side + side * t / n;
    if (std::none_of(lines.begin(), lines.end(), [&](double l) { return std::abs(l - at) < 1.0; }))
      lines.push_back(at);
  }
}

}  // namespace

std::vector<Vec2> joint_probe_points(const Vec2& face_mm, std::span<const Vec3> model_sizes_mm,
                                     double tolerance_mm) {
  std::vector<double> at_u, at_v;  // joints across u (lines along v) and across v
  for (const Vec3& s : model_sizes_mm)
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) {
        if (i == j) continue;
        const int n = parts(face_mm.x(), s[i], tolerance_mm);
        const int k = parts(face_mm.y(), s[j], tolerance_mm);
        if (n * k < 2) continue;
        add_divisions(at_u, face_mm.x(), n);
        add_divisions(at_v, face_mm.y(), k);
      }
  // A line paired with none of the other direction is probed where it crosses the face centre.
  std::vector<Vec2> out;
  for (size_t t = 0; t < std::max(at_u.size(), at_v.size()); ++t)
    out.emplace_back(t < at_u.size() ? at_u[t] : 0.0, t < at_v.size() ? at_v[t] : 0.0);
  return out;
}

}  // namespace depal::cell
