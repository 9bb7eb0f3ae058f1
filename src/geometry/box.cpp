#include "depal/geometry/box.hpp"

#include <cmath>
#include <limits>

namespace depal {

std::array<Vec3, 8> OrientedBox::corners_world() const {
  std::array<Vec3, 8> c;
  const Vec3 h = half();
  for (int i = 0; i < 8; ++i) {
    const Vec3 p_box((i & 1) ? h.x() : -h.x(), (i & 2) ? h.y() : -h.y(), (i & 4) ? h.z() : -h.z());
    c[static_cast<size_t>(i)] = T_world_box * p_box;
  }
  return c;
}

bool OrientedBox::contains(const Vec3& p_world, double margin_mm) const {
  const Vec3 p = T_world_box.inverse() * p_world;
  const Vec3 h = half() - Vec3::Constant(margin_mm);
  return (p.array().abs() < h.array()).all();
}

std::optional<RayHit> intersect_ray(const OrientedBox& box, const Vec3& origin_world,
                                    const Vec3& dir_world) {
  // Slab test in the box frame.
  const Mat3 Rt = box.T_world_box.linear().transpose();
  const Vec3 o = Rt * (origin_world - box.T_world_box.translation());
  const Vec3 d = Rt * dir_world;
  const Vec3 h = box.half();
  double t_near = -std::numeric_limits<double>::infinity();
  double t_far = std::numeric_limits<double>::infinity();
  int face = -1;
  for (int k = 0; k < 3; ++k) {
    if (std::abs(d[k]) < 1e-15) {
      if (std::abs(o[k]) > h[k]) return std::nullopt;
      continue;
    }
    double t1 = (-h[k] - o[k]) / d[k];
    double t2 = (h[k] - o[k]) / d[k];
    int f1 = 2 * k, f2 = 2 * k + 1;
    if (t1 > t2) {
      std::swap(t1, t2);
      std::swap(f1, f2);
    }
    if (t1 > t_near) {
      t_near = t1;
      face = f1;
    }
    t_far = std::min(t_far, t2);
    if (t_near > t_far) return std::nullopt;
  }
  if (t_near <= 0.0 || face < 0) return std::nullopt;
  Vec3 n_box = Vec3::Zero();
  n_box[face / 2] = (face % 2) ? 1.0 : -1.0;
  return RayHit{t_near, box.T_world_box.linear() * n_box, face};
}

}  // namespace depal
