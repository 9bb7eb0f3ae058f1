#pragma once
// Where each pixel's ray comes from, for the edge profiles' depth axis and the verification's
// ray tests: parallel rays (a downward-looking scanner far away), a central projection (a camera
// at a point) or a linear sweep (a line scanner moving along a path, its scan plane perpendicular
// to the motion: the ray to p starts at the point of the path nearest to p).

#include <limits>
#include <optional>

#include "depal/geometry/scan.hpp"

namespace depal::algo {

struct SensorRays {
  enum class Kind { kParallel, kCentral, kSwept };
  Kind kind = Kind::kParallel;
  Vec3 point = Vec3::Zero();        ///< kCentral: the centre; kSwept: a point on the path (mm)
  Vec3 direction = -Vec3::UnitZ();  ///< kParallel: the viewing direction; kSwept: the motion (unit)

  static SensorRays parallel(const Vec3& view_direction);
  static SensorRays central(const Vec3& centre);
  static SensorRays swept(const Vec3& path_point, const Vec3& motion);
  /// The origin of the ray that observed p (parallel rays: 100 m back along the direction).
  /// Inline: the edge stage asks it for every pixel of a camera image.
  Vec3 origin_for(const Vec3& p) const {
    switch (kind) {
      case Kind::kCentral:
        return point;
      case Kind::kSwept:
        return point + direction.dot(p - point) * direction;
      case Kind::kParallel:
        break;
    }
    return p - 1e5 * direction;
  }
  /// The same rays in another frame: T maps this frame's coordinates into the other.
  SensorRays transformed(const Iso3& T) const;
};

/// The image position (x = column, y = row) of the valid pixel within window_px (Chebyshev) of
/// `guess` whose ray passes nearest to p: where p is seen, or would be seen were it not occluded
/// or missing. nullopt when the window holds no valid pixel. Searched in 17 x 17 blocks moved
/// toward the best pixel (the ray distance falls steadily toward p's projection), so a wide
/// window costs little more than a small one. Pixels whose point lies more than max_behind_mm
/// beyond p along their ray are skipped (they see a surface behind p: a corner whose projection
/// falls just outside its own surface, e.g. into a camera shadow, is then placed on that surface's
/// edge, not on the floor or table behind); when the window holds only such pixels, the nearest
/// of them.
std::optional<Vec2> pixel_nearest_ray(
    const OrganizedCloud& cloud, const SensorRays& rays, const Vec3& p, const Vec2& guess,
    int window_px, double max_behind_mm = std::numeric_limits<double>::infinity());

/// The mean direction from each row to the next (mm steps between vertically adjacent valid
/// pixels, each under max_step_mm, normalised and averaged): a sweep's motion. nullopt when no
/// pair qualifies.
std::optional<Vec3> row_direction(const OrganizedCloud& cloud, double max_step_mm = 60.0);

}  // namespace depal::algo
