#pragma once
// The up direction of a cloud from its dominant support plane (the floor, table, pallet or a
// layer top: the largest plane in view), for clouds whose frame is not z-up (`--up auto`).
// Deterministic RANSAC on a subsample, then least-squares refits on all inliers.

#include <cstdint>
#include <string>

#include "depal/geometry/fit.hpp"
#include "depal/geometry/scan.hpp"

namespace depal::algo {

struct SupportPlaneConfig {
  /// Max orthogonal distance of an inlier: inlier_mm + inlier_mm_per_m2 * r^2 (mm), r = range
  /// from sensor_mm in metres. Depth cameras quantise and blur depth with the square of the range
  /// (Kinect: disparity steps of about 3.2 mm * r^2, noise 1.4 mm * r^2); a band narrower than
  /// two steps would fit one terrace of a far floor and tilt the plane. For constant-noise
  /// sensors (LMS sweeps) set inlier_mm_per_m2 = 0.
  double inlier_mm = 10.0;
  double inlier_mm_per_m2 = 4.5;
  int iterations = 400;    ///< RANSAC hypotheses
  int max_samples = 5000;  ///< valid points (random subset) that score each hypothesis
  /// Least-squares refits after RANSAC: the last on all valid points, the others on the subsample.
  int refinements = 3;
  std::uint64_t seed = 1;  ///< same seed and cloud -> same result
  /// Minimum distance (mm) between the three points of a hypothesis: tiny triangles give
  /// noisy normals.
  double min_spread_mm = 50.0;
  /// The sensor position in the cloud frame (mm): `up` points to its side of the plane. The
  /// origin for camera clouds (PCL's camera frame). A world-frame sweep needs its real position.
  Vec3 sensor_mm = Vec3::Zero();
  /// Refuse when the sensor is closer than this to the plane: up and down cannot be told apart
  /// (e.g. a world-frame cloud whose origin lies on the pallet top).
  double min_sensor_distance_mm = 100.0;
  /// The plane is accepted only with at least this fraction of the valid points as inliers.
  double min_inlier_fraction = 0.1;

  /// The inlier threshold (mm) of a point p (cloud frame, mm).
  double threshold_mm(const Vec3& p) const;
};

struct SupportPlaneResult {
  bool ok = false;
  std::string reason;       ///< why not, when !ok
  Vec3 up = Vec3::UnitZ();  ///< unit plane normal pointing to the sensor side, cloud frame
  Plane plane;              ///< the refitted plane, normal == up, mm, cloud frame
  int valid_points = 0;     ///< finite points in the cloud
  int inliers = 0;          ///< valid points within their threshold_mm of the final plane
  double rms_mm = 0.0;      ///< RMS orthogonal distance of the inliers
};

SupportPlaneResult estimate_support_plane(const OrganizedCloud& cloud,
                                          const SupportPlaneConfig& config = {});

/// R_zup_cloud: a rotation taking `up` (cloud frame, any length > 0) onto +z, so that
/// p_zup = R * p_cloud has z pointing up: the smallest such rotation when up.z >= -0.5, else a half
/// turn about x followed by the smallest one. Throws std::invalid_argument for a zero/NaN vector.
Mat3 rotation_to_z_up(const Vec3& up);

}  // namespace depal::algo
