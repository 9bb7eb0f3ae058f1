#include "depal/algorithms/sensor_rays.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace depal::algo {

namespace {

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

Vec3 SensorRays::origin_for(const Vec3& p) const {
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

SensorRays SensorRays::transformed(const Iso3& T) const {
  SensorRays r = *this;
  r.point = T * point;
  r.direction = T.linear() * direction;
  return r;
}

std::optional<Vec2> pixel_nearest_ray(const OrganizedCloud& cloud, const SensorRays& rays,
                                      const Vec3& p, const Vec2& guess, int window_px) {
  if (!guess.allFinite()) return std::nullopt;
  const int x0 = static_cast<int>(std::lround(guess.x())),
            y0 = static_cast<int>(std::lround(guess.y()));
  std::optional<Vec2> best;
  double best_d2 = 0.0;
  for (int y = std::max(0, y0 - window_px); y <= std::min(cloud.height - 1, y0 + window_px); ++y) {
    for (int x = std::max(0, x0 - window_px); x <= std::min(cloud.width - 1, x0 + window_px); ++x) {
      const Vec3& q = cloud.at(y, x);
      if (!OrganizedCloud::valid(q)) continue;
      const Vec3 ray = q - rays.origin_for(q);
      const double n2 = ray.squaredNorm();
      if (n2 < 1e-12) continue;
      const double d2 = (p - q).cross(ray).squaredNorm() / n2;  // p to the pixel's ray line
      if (!best || d2 < best_d2) best = Vec2(x, y), best_d2 = d2;
    }
  }
  return best;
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
