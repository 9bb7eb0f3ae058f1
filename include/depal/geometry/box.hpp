#pragma once
// Oriented boxes (cuboids): the shape of every box, the pallet and obstacles.

#include <array>
#include <optional>

#include "depal/geometry/types.hpp"

namespace depal {

/// A cuboid with its centre and axes given by T_world_box; size = full edge lengths (mm) along
/// the box's x, y, z axes. Invariant: size > 0 componentwise, T_world_box is rigid.
struct OrientedBox {
  Iso3 T_world_box = Iso3::Identity();
  Vec3 size_mm = Vec3::Ones();

  Vec3 half() const { return 0.5 * size_mm; }
  Vec3 centre() const { return T_world_box.translation(); }
  /// The 8 corners in world coordinates, index bit k set = +half along axis k.
  std::array<Vec3, 8> corners_world() const;
  /// True when p_world lies inside the box shrunk by margin_mm on every side.
  bool contains(const Vec3& p_world, double margin_mm = 0.0) const;
};

/// Ray hit on a box: distance along the (unit) ray and the outward unit normal of the face hit.
struct RayHit {
  double distance_mm;
  Vec3 normal_world;
  int face;  ///< 0..5: -x, +x, -y, +y, -z, +z of the box frame
};

/// First intersection (distance > 0) of the ray origin + s * dir (dir unit) with the box surface,
/// entering from outside; nullopt when the ray misses or starts inside.
std::optional<RayHit> intersect_ray(const OrientedBox& box, const Vec3& origin_world,
                                    const Vec3& dir_world);

}  // namespace depal
