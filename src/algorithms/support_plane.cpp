#include "depal/algorithms/support_plane.hpp"

#include <cmath>
#include <random>
#include <stdexcept>
#include <vector>

namespace depal::algo {

namespace {

/// A valid point and its inlier threshold (which grows with its range).
struct Sample {
  Vec3 p;
  double threshold_mm;
};

bool is_inlier(const Sample& s, const Vec3& normal, double offset) {
  return std::abs(normal.dot(s.p) - offset) <= s.threshold_mm;
}

std::vector<Vec3> inliers_of(const std::vector<Sample>& samples, const Vec3& normal,
                             double offset) {
  std::vector<Vec3> out;
  for (const Sample& s : samples)
    if (is_inlier(s, normal, offset)) out.push_back(s.p);
  return out;
}

}  // namespace

double SupportPlaneConfig::threshold_mm(const Vec3& p) const {
  return inlier_mm + inlier_mm_per_m2 * (p - sensor_mm).squaredNorm() * 1e-6;
}

SupportPlaneResult estimate_support_plane(const OrganizedCloud& cloud,
                                          const SupportPlaneConfig& config) {
  SupportPlaneResult r;
  std::vector<Sample> valid;
  valid.reserve(cloud.points_mm.size());
  for (const Vec3& p : cloud.points_mm)
    if (p.allFinite()) valid.push_back({p, config.threshold_mm(p)});
  r.valid_points = static_cast<int>(valid.size());
  if (valid.size() < 3) {
    r.reason = "fewer than 3 valid points";
    return r;
  }
  std::mt19937_64 rng(config.seed);
  const auto pick = [&](size_t n) { return static_cast<size_t>(rng() % n); };
  std::vector<Sample> samples;
  if (valid.size() <= static_cast<size_t>(config.max_samples)) {
    samples = valid;
  } else {
    samples.reserve(static_cast<size_t>(config.max_samples));
    for (int i = 0; i < config.max_samples; ++i) samples.push_back(valid[pick(valid.size())]);
  }
  const double spread2 = config.min_spread_mm * config.min_spread_mm;
  int best_count = 0;
  Vec3 best_normal = Vec3::UnitZ();
  double best_offset = 0.0;
  for (int it = 0; it < config.iterations; ++it) {
    const Vec3& a = samples[pick(samples.size())].p;
    const Vec3& b = samples[pick(samples.size())].p;
    const Vec3& c = samples[pick(samples.size())].p;
    if ((a - b).squaredNorm() < spread2 || (a - c).squaredNorm() < spread2 ||
        (b - c).squaredNorm() < spread2)
      continue;
    Vec3 n = (b - a).cross(c - a);
    // Nearly collinear triples define no plane: |n| = |ab| |ac| sin(angle).
    if (n.norm() < 0.05 * (b - a).norm() * (c - a).norm()) continue;
    n.normalize();
    const double d = n.dot(a);
    int count = 0;
    for (const Sample& s : samples) count += is_inlier(s, n, d);
    if (count > best_count) {
      best_count = count;
      best_normal = n;
      best_offset = d;
    }
  }
  if (best_count < 3) {
    r.reason = "no plane hypothesis (points too close together or collinear)";
    return r;
  }
  // Refine on the subsample (cheap), then one refit on every valid inlier (accurate).
  Plane plane;
  plane.normal = best_normal;
  plane.offset = best_offset;
  for (int k = 0; k <= config.refinements; ++k) {
    const auto fit =
        fit_plane(inliers_of(k < config.refinements ? samples : valid, plane.normal, plane.offset));
    if (!fit) {
      r.reason = "inliers are degenerate (collinear)";
      return r;
    }
    plane = *fit;
  }
  if (plane.normal.dot(config.sensor_mm - plane.centroid) < 0) {
    plane.normal = -plane.normal;
    plane.offset = -plane.offset;
  }
  double ss = 0.0;
  for (const Sample& s : valid) {
    if (!is_inlier(s, plane.normal, plane.offset)) continue;
    ++r.inliers;
    ss += std::pow(plane.signed_distance(s.p), 2);
  }
  r.rms_mm = r.inliers == 0 ? 0.0 : std::sqrt(ss / r.inliers);
  r.plane = plane;
  r.up = plane.normal;
  if (r.inliers < config.min_inlier_fraction * r.valid_points) {
    r.reason = "largest plane holds only " + std::to_string(r.inliers) + " of " +
               std::to_string(r.valid_points) + " valid points";
    return r;
  }
  const double sensor_distance = plane.signed_distance(config.sensor_mm);
  if (sensor_distance < config.min_sensor_distance_mm) {
    r.reason = "the sensor position lies " + std::to_string(static_cast<int>(sensor_distance)) +
               " mm from the plane: up and down are ambiguous (give the sensor position or the "
               "up direction)";
    return r;
  }
  r.ok = true;
  return r;
}

Mat3 rotation_to_z_up(const Vec3& up) {
  if (!up.allFinite() || up.norm() < 1e-12)
    throw std::invalid_argument("up direction must be a non-zero vector");
  const Vec3 u = up.normalized();
  // Near -z the minimal rotation is ill-conditioned (Eigen's fallback loses ~1e-9): flip about x
  // first, then rotate the nearly-up vector.
  if (u.z() < -0.5) {
    const Mat3 flip = Eigen::AngleAxisd(kPi, Vec3::UnitX()).toRotationMatrix();
    return Quat::FromTwoVectors(flip * u, Vec3::UnitZ()).toRotationMatrix() * flip;
  }
  return Quat::FromTwoVectors(u, Vec3::UnitZ()).toRotationMatrix();
}

}  // namespace depal::algo
