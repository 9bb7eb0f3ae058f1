#include "depal/sim/scene.hpp"

#include <cmath>

#include "depal/geometry/box_overlap.hpp"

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
  const double base_radius = base.half().norm();
  // A box lies on `base` when, lowered by the tolerance, it would interpenetrate base (an exact
  // separating-axis test, so even a sliver of overlap counts) and its centre is above base's.
  // Boxes leaning on base from the side are reported too: lifting base would move them.
  for (size_t j = 0; j < boxes.size(); ++j) {
    if (static_cast<int>(j) == index || !boxes[j].present) continue;
    OrientedBox lowered = boxes[j].box;
    if (lowered.centre().z() <= base.centre().z()) continue;
    if ((lowered.centre() - base.centre()).norm() >
        base_radius + lowered.half().norm() + tolerance_mm)
      continue;
    lowered.T_world_box.translation().z() -= tolerance_mm;
    if (boxes_overlap(base, lowered)) result.push_back(static_cast<int>(j));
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
    const OrientedBox& box = scene.boxes[i].box;
    // Bounding-sphere rejection before the slab test: most rays miss most boxes.
    const Vec3 to_centre = box.centre() - origin_world;
    const double along = to_centre.dot(dir_world);
    const double r2 = box.half().squaredNorm();
    const double off2 = to_centre.squaredNorm() - along * along;
    if (off2 > r2) continue;
    const double r = std::sqrt(r2);
    if (along + r < 0.0) continue;
    if (along - r > (best ? best->distance_mm : max_range_mm)) continue;
    consider(intersect_ray(box, origin_world, dir_world), static_cast<int>(i));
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
