#pragma once
// The simulated world: a pallet on the ground and boxes on it, in the pallet (world) frame:
// origin at the centre of the pallet's top surface, z up, x along the pallet length. mm.

#include <optional>
#include <string>
#include <vector>

#include "depal/geometry/box.hpp"

namespace depal::sim {

struct Pallet {
  Vec2 size_mm{1100.0, 600.0};     ///< length (x) and width (y) of the top surface (paper 001)
  double base_height_mm = 1000.0;  ///< H_p: height of the pallet's top surface above the ground
};

struct SceneBox {
  OrientedBox box;      ///< pose and full size, world frame
  std::string model;    ///< model name (may be empty)
  bool present = true;  ///< false once picked: rays pass through, index stays stable
};

struct Scene {
  Pallet pallet;
  std::vector<SceneBox> boxes;

  /// The pallet body as a box (from the ground up to z = 0).
  OrientedBox pallet_body() const;
  /// Indices of the present boxes that rest on (or lean on) box `index`: their centre is higher
  /// than its centre and, lowered by tolerance_mm, they would interpenetrate it (exact
  /// separating-axis test). Box `index` cannot be lifted while any of them is there.
  std::vector<int> boxes_on_top_of(int index, double tolerance_mm = 2.0) const;
};

/// What a ray hit: a box (index >= 0), the pallet (kPalletHit) or the ground (kGroundHit).
inline constexpr int kPalletHit = -1;
inline constexpr int kGroundHit = -2;

struct SceneHit {
  double distance_mm;
  Vec3 normal_world;
  int what;  ///< box index, kPalletHit or kGroundHit
};

/// First surface hit by origin + s * dir (dir unit, s in (0, max_range_mm]); nullopt = no return.
std::optional<SceneHit> raycast(const Scene& scene, const Vec3& origin_world, const Vec3& dir_world,
                                double max_range_mm);

}  // namespace depal::sim
