#pragma once
// A 3D (depth) camera model in the style of a Kinect: pinhole projection, depth noise growing
// with the square of the depth, disparity quantisation, missing returns at steep incidence and
// outside the depth range, mixed ("flying") pixels at depth edges. Seeded and deterministic.
//
// Camera frame (OpenCV convention): x right along the image rows, y down along the columns,
// z forward along the optical axis. Pixel (u, v) = (column, row); pixel centres sit at integer
// coordinates, so the centre of the image is (cx, cy) = ((width - 1) / 2, (height - 1) / 2).

#include <cstdint>
#include <optional>

#include "depal/geometry/scan.hpp"
#include "depal/sim/scene.hpp"

namespace depal::sim {

struct CameraIntrinsics {
  int width = 640;                ///< pixels (columns)
  int height = 480;               ///< pixels (rows)
  double fx = 525.0, fy = 525.0;  ///< focal lengths, pixels (Kinect v1 depth camera)
  double cx = 319.5, cy = 239.5;  ///< principal point, pixels
};

struct CameraConfig {
  CameraIntrinsics intrinsics;
  /// Camera pose in the world: by default 2 m above the centre of the pallet top, looking
  /// straight down, image x along world x (so image rows run along the pallet length). From
  /// there the whole 1.5 m pallet stays in the image up to the 700 mm pile height limit.
  Iso3 T_world_camera = default_pose();
  double min_depth_mm = 500.0;   ///< closer than this (along the optical axis): no return
  double max_depth_mm = 4000.0;  ///< farther than this: no return
  /// Depth noise: 1-sigma = noise_base_mm + noise_k_per_mm * z^2 (z in mm); the default k
  /// gives 5.7 mm at 2 m (the Kinect's 1.425e-3 m^-1 z^2).
  double noise_base_mm = 0.5;
  double noise_k_per_mm = 1.425e-6;
  /// Depth quantisation through disparity steps: z = fx * baseline / d with d rounded to
  /// multiples of disparity_step_px (12.7 mm steps at 2 m by default). 0 disables it.
  double disparity_baseline_mm = 75.0;
  double disparity_step_px = 0.125;
  /// Angle between the ray and the surface normal beyond which nothing returns.
  double max_incidence_deg = 75.0;
  /// Mixed pixels: a pixel whose ideal depth differs from a 4-neighbour's by more than
  /// edge_threshold_mm (or whose neighbour has no return) is resampled with
  /// footprint_samples^2 sub-rays over footprint_scale pixels; its depth is the mean over the
  /// sub-rays that hit, no return when fewer than min_return_fraction of them hit.
  double edge_threshold_mm = 20.0;
  int footprint_samples = 3;  ///< 1 = ideal thin rays, no mixed pixels
  double footprint_scale = 1.0;
  double min_return_fraction = 0.5;
  double dropout_probability = 0.0;  ///< independent chance that a pixel gives no return
  std::uint64_t seed = 1;

  static Iso3 default_pose();
  /// Throws std::invalid_argument naming the first bad field.
  void validate() const;
};

struct CameraFrame {
  /// width x height pixel grid (row = image row v, column = u); points in the world frame, mm;
  /// no return = NaN. label = 1 + index of the box hit by the pixel's central ray, 0 otherwise.
  OrganizedCloud cloud;
  Iso3 T_world_camera = Iso3::Identity();
};

class CameraSensor {
 public:
  explicit CameraSensor(CameraConfig config);

  const CameraConfig& config() const { return config_; }
  /// Unit direction (camera frame) of the ray through pixel (u, v).
  Vec3 ray_camera(double u, double v) const;
  /// Pixel coordinates (u, v) of a world point in front of the camera (nullopt behind it); the
  /// point may project outside the image.
  std::optional<Vec2> project(const Vec3& p_world) const;
  /// One depth frame. Deterministic: the noise sequence restarts from config.seed on every call.
  CameraFrame capture(const Scene& scene) const;
  /// The camera centre (world) when p_world projects inside the image with a depth inside the
  /// depth range; nullopt otherwise. Line of sight is not checked.
  std::optional<Vec3> viewpoint(const Vec3& p_world) const;

 private:
  CameraConfig config_;
};

}  // namespace depal::sim
