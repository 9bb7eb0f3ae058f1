#include "depal/algorithms/sensor_rays.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace depal::algo {

namespace {

constexpr double kNoLimit = std::numeric_limits<double>::infinity();

Vec3 unit(const Vec3& v, const char* what) {
  if (!v.allFinite() || v.norm() < 1e-12)
    throw std::invalid_argument(std::string("sensor rays: ") + what +
                                " must be a finite non-zero vector");
  return v.normalized();
}

}  // namespace

SensorRays SensorRays::parallel(const Vec3& view_direction) {
  return {Kind::kParallel, Vec3::Zero(), unit(view_direction, "the viewing direction")};
}

SensorRays SensorRays::central(const Vec3& centre) {
  if (!centre.allFinite()) throw std::invalid_argument("sensor rays: the centre must be finite");
  return {Kind::kCentral, centre, -Vec3::UnitZ()};
}

SensorRays SensorRays::swept(const Vec3& path_point, const Vec3& motion) {
  if (!path_point.allFinite())
    throw std::invalid_argument("sensor rays: the path point must be finite");
  return {Kind::kSwept, path_point, unit(motion, "the motion")};
}

SensorRays SensorRays::transformed(const Iso3& T) const {
  SensorRays r = *this;
  r.point = T * point;
  r.direction = T.linear() * direction;
  return r;
}

namespace {

// The valid pixel of the rectangle [x0, x1] x [y0, y1] (clipped to the image) whose ray passes
// nearest to p, and its squared distance; pixels whose point lies more than max_behind_mm
// beyond p along the ray are skipped.
struct NearestRay {
  const OrganizedCloud& cloud;
  const SensorRays& rays;
  const Vec3& p;
  double max_behind_mm;
  std::optional<Vec2> best;
  double best_d2 = 0.0;

  void search(int x0, int y0, int x1, int y1) {
    for (int y = std::max(0, y0); y <= std::min(cloud.height - 1, y1); ++y) {
      for (int x = std::max(0, x0); x <= std::min(cloud.width - 1, x1); ++x) {
        const Vec3& q = cloud.at(y, x);
        if (!OrganizedCloud::valid(q)) continue;
        const Vec3 ray = q - rays.origin_for(q);
        const double n2 = ray.squaredNorm();
        if (n2 < 1e-12) continue;
        if (max_behind_mm < kNoLimit && (q - p).dot(ray) > max_behind_mm * std::sqrt(n2)) continue;
        const double d2 = (p - q).cross(ray).squaredNorm() / n2;  // p to the pixel's ray line
        if (!best || d2 < best_d2) best = Vec2(x, y), best_d2 = d2;
      }
    }
  }
};

}  // namespace

std::optional<Vec2> pixel_nearest_ray(const OrganizedCloud& cloud, const SensorRays& rays,
                                      const Vec3& p, const Vec2& guess, int window_px,
                                      double max_behind_mm) {
  if (!guess.allFinite()) return std::nullopt;
  const int gx = static_cast<int>(std::lround(guess.x())),
            gy = static_cast<int>(std::lround(guess.y()));
  const int wx0 = gx - window_px, wx1 = gx + window_px, wy0 = gy - window_px, wy1 = gy + window_px;
  // The ray distance falls steadily toward p's projection, so a block of kBlock pixels around
  // the current best, moved while the best lies on its border, finds the window's minimum with
  // a fraction of the work of searching a large window whole (which stays the fallback when
  // the first block holds no valid pixel).
  constexpr int kBlock = 8;
  NearestRay n{cloud, rays, p, max_behind_mm, std::nullopt, 0.0};
  int cx = gx, cy = gy;
  for (;;) {
    const int x0 = std::max(wx0, cx - kBlock), x1 = std::min(wx1, cx + kBlock);
    const int y0 = std::max(wy0, cy - kBlock), y1 = std::min(wy1, cy + kBlock);
    n.search(x0, y0, x1, y1);
    if (!n.best) {
      n.search(wx0, wy0, wx1, wy1);
      if (!n.best && max_behind_mm < kNoLimit)  // every pixel sees past p: the nearest of them
        return pixel_nearest_ray(cloud, rays, p, guess, window_px, kNoLimit);
      return n.best;
    }
    const int bx = static_cast<int>(n.best->x()), by = static_cast<int>(n.best->y());
    const bool on_border = (bx == x0 && x0 > wx0) || (bx == x1 && x1 < wx1) ||
                           (by == y0 && y0 > wy0) || (by == y1 && y1 < wy1);
    if (!on_border || (bx == cx && by == cy)) return n.best;
    cx = bx;
    cy = by;
  }
}

std::optional<Vec3> row_direction(const OrganizedCloud& cloud, double max_step_mm) {
  Vec3 sum = Vec3::Zero();
  for (int r = 0; r + 1 < cloud.height; ++r)
    for (int c = 0; c < cloud.width; ++c) {
      const Vec3& a = cloud.at(r, c);
      const Vec3& b = cloud.at(r + 1, c);
      if (!OrganizedCloud::valid(a) || !OrganizedCloud::valid(b)) continue;
      const Vec3 d = b - a;
      const double n = d.norm();
      if (n > 1e-9 && n < max_step_mm) sum += d / n;
    }
  if (sum.norm() < 1e-9) return std::nullopt;
  return sum.normalized();
}

}  // namespace depal::algo
