#include <gtest/gtest.h>

#include <cmath>

#include "depal/sim/camera3d.hpp"
#include "support/sim_fixtures.hpp"

namespace depal::sim {
namespace {

Scene box_at(const Vec3& centre) {
  Scene s;
  s.pallet.size_mm = Vec2(1500, 700);
  s.boxes.push_back(test::scene_box(centre, Vec3(400, 300, 180)));
  return s;
}

/// No noise, no quantisation, thin rays.
CameraConfig ideal_config() {
  CameraConfig c;
  c.noise_base_mm = 0.0;
  c.noise_k_per_mm = 0.0;
  c.disparity_baseline_mm = 0.0;
  c.footprint_samples = 1;
  return c;
}

/// A quarter-resolution camera (160 x 120, same field of view) keeps the tests fast where the
/// full image adds nothing.
CameraConfig quarter(CameraConfig c) {
  c.intrinsics = CameraIntrinsics{160, 120, 131.25, 131.25, 79.5, 59.5};
  return c;
}

int count_valid(const OrganizedCloud& c) {
  int n = 0;
  for (const Vec3& p : c.points_mm) n += OrganizedCloud::valid(p);
  return n;
}

TEST(Camera3d, ProjectionRoundTrip) {
  const CameraSensor cam(ideal_config());
  const CameraFrame f = cam.capture(box_at(Vec3(100, -50, 90)));
  ASSERT_EQ(f.cloud.width, 640);
  ASSERT_EQ(f.cloud.height, 480);
  int checked = 0;
  for (int r = 0; r < 480; r += 7)
    for (int c = 0; c < 640; c += 7) {
      const Vec3& p = f.cloud.at(r, c);
      if (!OrganizedCloud::valid(p)) continue;
      const auto uv = cam.project(p);
      ASSERT_TRUE(uv.has_value());
      EXPECT_NEAR(uv->x(), c, 1e-6);
      EXPECT_NEAR(uv->y(), r, 1e-6);
      // The point lies on the pixel's ray.
      const Vec3 d_world = f.T_world_camera.linear() * cam.ray_camera(c, r);
      EXPECT_NEAR((p - f.T_world_camera.translation()).normalized().dot(d_world), 1.0, 1e-12);
      ++checked;
    }
  EXPECT_GT(checked, 5000);
  // Looking down from 2 m: the image centre sees the box top at z = 180.
  EXPECT_NEAR(f.cloud.at(240, 320).z(), 180.0, 1e-6);
  EXPECT_FALSE(cam.project(Vec3(0, 0, 2000)).has_value());  // behind the camera
}

TEST(Camera3d, BoxTopWithinDepthNoise) {
  const CameraConfig cfg;
  const CameraFrame f = CameraSensor(cfg).capture(box_at(Vec3(0, 0, 90)));
  int n = 0;
  double sum = 0.0, sum2 = 0.0;
  for (int r = 0; r < 480; ++r)
    for (int c = 0; c < 640; ++c) {
      const Vec3& p = f.cloud.at(r, c);
      if (!OrganizedCloud::valid(p) || std::abs(p.x()) > 180 || std::abs(p.y()) > 130) continue;
      EXPECT_EQ(f.cloud.label[static_cast<size_t>(r * 640 + c)], 1u);
      // depth 1820 mm: sigma 0.5 + 1.425e-6 z^2 = 5.2 mm, disparity step 10.5 mm
      EXPECT_NEAR(p.z(), 180.0, 5 * 5.2 + 10.6);
      sum += p.z() - 180.0;
      sum2 += (p.z() - 180.0) * (p.z() - 180.0);
      ++n;
    }
  ASSERT_GT(n, 6000);
  const double mean = sum / n, sigma = std::sqrt(sum2 / n - mean * mean);
  EXPECT_NEAR(mean, 0.0, 1.0);
  EXPECT_GT(sigma, 4.5);  // sqrt(5.2^2 + 10.5^2 / 12) = 6.0
  EXPECT_LT(sigma, 7.5);
}

TEST(Camera3d, DepthIsQuantisedInDisparity) {
  CameraConfig cfg = quarter(ideal_config());
  cfg.disparity_baseline_mm = 75.0;
  const CameraFrame f = CameraSensor(cfg).capture(box_at(Vec3(0, 0, 90)));
  const double fb = cfg.intrinsics.fx * 75.0;
  int n = 0;
  for (const Vec3& p : f.cloud.points_mm) {
    if (!OrganizedCloud::valid(p)) continue;
    const double depth = (f.T_world_camera.inverse() * p).z();
    const double steps = fb / depth / cfg.disparity_step_px;
    EXPECT_NEAR(steps, std::round(steps), 1e-6);
    ++n;
  }
  EXPECT_GT(n, 160 * 120 / 2);
}

TEST(Camera3d, NoReturnAtSteepIncidence) {
  // The box's -x face (x = 300) faces the camera at about 81 deg incidence.
  const Scene s = box_at(Vec3(500, 0, 90));
  auto face_points = [&](const CameraConfig& cfg) {
    const CameraFrame f = CameraSensor(cfg).capture(s);
    int n = 0;
    for (const Vec3& p : f.cloud.points_mm)
      n += OrganizedCloud::valid(p) && std::abs(p.x() - 300.0) < 1e-6 && p.z() > 5 && p.z() < 175;
    return n;
  };
  CameraConfig cfg = quarter(ideal_config());
  EXPECT_EQ(face_points(cfg), 0);
  cfg.max_incidence_deg = 89.0;
  EXPECT_GT(face_points(cfg), 10);
}

TEST(Camera3d, NoReturnOutsideDepthRange) {
  const Scene s = box_at(Vec3(0, 0, 90));
  CameraConfig cfg = quarter(ideal_config());
  cfg.max_depth_mm = 1900.0;  // box top at 1820, pallet at 2000
  const CameraFrame f = CameraSensor(cfg).capture(s);
  for (const Vec3& p : f.cloud.points_mm)
    if (OrganizedCloud::valid(p)) {
      EXPECT_NEAR(p.z(), 180.0, 1e-6);
    }
  EXPECT_GT(count_valid(f.cloud), 300);
  cfg.max_depth_mm = 1000.0;
  EXPECT_EQ(count_valid(CameraSensor(cfg).capture(s).cloud), 0);
}

TEST(Camera3d, MixedPixelsAtDepthEdges) {
  const Scene s = box_at(Vec3(0, 0, 90));
  CameraConfig cfg = quarter(ideal_config());
  auto mixed = [&](const CameraConfig& c) {
    int n = 0;
    for (const Vec3& p : CameraSensor(c).capture(s).cloud.points_mm) {
      if (!OrganizedCloud::valid(p) || p.z() < 1.0 || p.z() > 179.0) continue;
      // Off every surface (the side faces are invisible from above the box): a mixed pixel
      // near the box outline.
      EXPECT_LT((p.head<2>().cwiseAbs() - Vec2(200, 150)).cwiseAbs().minCoeff(), 60.0);
      ++n;
    }
    return n;
  };
  EXPECT_EQ(mixed(cfg), 0);
  cfg.footprint_samples = 3;
  EXPECT_GT(mixed(cfg), 20);
}

TEST(Camera3d, DeterministicForSameSeed) {
  const Scene s = box_at(Vec3(0, 0, 90));
  CameraConfig cfg = quarter(CameraConfig{});
  const CameraFrame a = CameraSensor(cfg).capture(s), b = CameraSensor(cfg).capture(s);
  cfg.seed = 2;
  const CameraFrame c = CameraSensor(cfg).capture(s);
  test::expect_identical_clouds(a.cloud, b.cloud);
  const int differ = test::differing_pixels(a.cloud, c.cloud);
  EXPECT_GT(differ, 500);
}

TEST(Camera3d, RejectsBadConfig) {
  CameraConfig c;
  c.intrinsics.fx = 0.0;
  EXPECT_THROW(CameraSensor{c}, std::invalid_argument);
  c = CameraConfig{};
  c.T_world_camera.linear() *= 2.0;
  EXPECT_THROW(CameraSensor{c}, std::invalid_argument);
  c = CameraConfig{};
  c.max_depth_mm = c.min_depth_mm;
  EXPECT_THROW(CameraSensor{c}, std::invalid_argument);
}

}  // namespace
}  // namespace depal::sim
