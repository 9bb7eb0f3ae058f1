#include <gtest/gtest.h>

#include "depal/geometry/pose.hpp"
#include "depal/sim/lms_scanner.hpp"
#include "support/sim_fixtures.hpp"

namespace depal::sim {
namespace {

Scene one_box_scene() {
  Scene s;
  s.boxes.push_back(test::scene_box(Vec3(0, 0, 75), Vec3(350, 250, 150)));
  return s;
}

// Sensor looking horizontally at the box's side at mid height, from 1 m away along -x.
Iso3 sensor_pose() {
  Iso3 T = Iso3::Identity();
  T.translation() = Vec3(-1175.0, 0.0, 75.0);
  return T;
}

TEST(LmsScanner, DeterministicForSameSeed) {
  const Scene s = one_box_scene();
  LmsScanner a(LmsConfig::lms200_paper()), b(LmsConfig::lms200_paper());
  const auto sa = a.scan(s, sensor_pose()), sb = b.scan(s, sensor_pose());
  ASSERT_EQ(sa.beams.size(), 401u);
  for (size_t i = 0; i < sa.beams.size(); ++i) {
    EXPECT_EQ(sa.beams[i].valid(), sb.beams[i].valid());
    if (sa.beams[i].valid()) {
      EXPECT_EQ(sa.beams[i].range_mm, sb.beams[i].range_mm);
    }
  }
}

TEST(LmsScanner, IdealRangeMatchesGeometryAndNoiseIsQuantised) {
  const Scene s = one_box_scene();
  LmsConfig cfg = LmsConfig::lms200_paper();
  LmsScanner sc(cfg);
  const auto ideal = sc.scan_ideal(s, sensor_pose());
  const auto& centre = ideal.beams[200];  // angle 0: straight at the box face at x = -175
  EXPECT_NEAR(centre.angle_rad, 0.0, 1e-12);
  EXPECT_NEAR(centre.range_mm, 1000.0, 1e-9);
  const auto noisy = sc.scan(s, sensor_pose());
  int n = 0;
  for (const auto& b : noisy.beams) {
    if (!b.valid()) continue;
    EXPECT_NEAR(std::fmod(b.range_mm, 10.0), 0.0, 1e-9);
    ++n;
  }
  EXPECT_GT(n, 20);
}

TEST(LmsScanner, MixedPixelsAtJumpEdge) {
  // Two walls at different depths side by side: a wide footprint straddling the step returns a
  // range strictly between the two surfaces.
  Scene s;
  SceneBox near_box, far_box;
  near_box.box.size_mm = Vec3(100, 1000, 100);
  near_box.box.T_world_box.translation() = Vec3(1050, -500, 50);
  far_box.box.size_mm = Vec3(100, 1000, 100);
  far_box.box.T_world_box.translation() = Vec3(1550, 500, 50);
  s.boxes = {near_box, far_box};
  LmsConfig cfg;
  cfg.random_error_mm = 0.0;
  cfg.resolution_mm = 0.0;
  cfg.start_angle_deg = -10;
  cfg.step_deg = 0.25;
  cfg.beam_count = 81;
  cfg.beam_divergence_deg = 1.0;
  cfg.footprint_samples = 9;
  LmsScanner sc(cfg);
  Iso3 T = Iso3::Identity();
  T.translation() = Vec3(0, 0, 50);
  const auto scan = sc.scan(s, T);
  int mixed = 0;
  for (const auto& b : scan.beams)
    if (b.valid() && b.range_mm > 1050.0 && b.range_mm < 1450.0) ++mixed;
  EXPECT_GE(mixed, 1);
}

TEST(LmsScanner, RejectsBadConfig) {
  LmsConfig cfg;
  cfg.step_deg = 1.0;
  cfg.beam_count = 200;  // 199 deg field of view
  EXPECT_THROW(LmsScanner{cfg}, std::invalid_argument);
}

}  // namespace
}  // namespace depal::sim
