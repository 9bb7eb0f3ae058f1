#include "depal/sim/scene.hpp"

#include <cmath>

namespace depal::sim {

OrientedBox Scene::pallet_body() const {
  OrientedBox b;
  b.size_mm = Vec3(pallet.size_mm.x(), pallet.size_mm.y(), pallet.base_height_mm);
  b.T_world_box.translation() = Vec3(0.0, 0.0, -0.5 * pallet.base_height_mm);
  return b;
}

std::vector<int> Scene::boxes_on_top_of(int index, double tolerance_mm) const {
  std::vector<int> result;
  const OrientedBox& base = boxes[static_cast<size_t>(index)].box;
  // A box lies on `base` when some of its corners/bottom points sit inside base's volume grown
  // upward by the tolerance and its centre is above base's centre.
  OrientedBox grown = base;
  grown.size_mm += Vec3::Constant(2.0 * tolerance_mm);
  for (size_t j = 0; j < boxes.size(); ++j) {
    if (static_cast<int>(j) == index || !boxes[j].present) continue;
    const OrientedBox& other = boxes[j].box;
    if (other.centre().z() <= base.centre().z()) continue;
    // Sample the other box's lowest face densely enough to catch partial overlaps.
    const auto corners = other.corners_world();
    double zmin = corners[0].z();
    for (const auto& c : corners) zmin = std::min(zmin, c.z());
    bool touching = false;
    const Vec3 h = other.half();
    for (int iu = 0; iu <= 8 && !touching; ++iu) {
      for (int iv = 0; iv <= 8 && !touching; ++iv) {
        for (int iw = 0; iw <= 8 && !touching; ++iw) {
          const Vec3 p_box(-h.x() + h.x() * iu / 4.0, -h.y() + h.y() * iv / 4.0,
                           -h.z() + h.z() * iw / 4.0);
          const Vec3 p = other.T_world_box * p_box;
          if (p.z() > zmin + tolerance_mm + 1e-9) continue;
          touching = grown.contains(p);
        }
      }
    }
    if (touching) result.push_back(static_cast<int>(j));
  }
  return result;
}

std::optional<SceneHit> raycast(const Scene& scene, const Vec3& origin_world, const Vec3& dir_world,
                                double max_range_mm) {
  std::optional<SceneHit> best;
  auto consider = [&](const std::optional<RayHit>& h, int what) {
    if (h && h->distance_mm <= max_range_mm && (!best || h->distance_mm < best->distance_mm))
      best = SceneHit{h->distance_mm, h->normal_world, what};
  };
  for (size_t i = 0; i < scene.boxes.size(); ++i) {
    if (!scene.boxes[i].present) continue;
    consider(intersect_ray(scene.boxes[i].box, origin_world, dir_world), static_cast<int>(i));
  }
  consider(intersect_ray(scene.pallet_body(), origin_world, dir_world), kPalletHit);
  // Ground plane z = -base_height.
  const double zg = -scene.pallet.base_height_mm;
  if (dir_world.z() < -1e-12 && origin_world.z() > zg) {
    const double s = (zg - origin_world.z()) / dir_world.z();
    if (s > 0.0 && s <= max_range_mm && (!best || s < best->distance_mm))
      best = SceneHit{s, Vec3::UnitZ(), kGroundHit};
  }
  return best;
}

}  // namespace depal::sim
