#include <gtest/gtest.h>

#include "depal/sim/scenario3d.hpp"
#include "support/sim_fixtures.hpp"

namespace depal::sim {
namespace {

TEST(Scenario3d, SweepAndCameraShapesAndTruth) {
  const Scenario3d sw = simulate_scenario(SceneKind::jumbled, SensorKind::sweep, 4);
  EXPECT_EQ(sw.cloud.width, 401);
  EXPECT_EQ(sw.cloud.height, 151);
  EXPECT_EQ(sw.T_world_sensor.size(), 151u);
  EXPECT_EQ(sw.truth.size(), sw.scene.boxes.size());
  EXPECT_EQ(sw.models.size(), 2u);
  const Scenario3d cam = simulate_scenario(SceneKind::jumbled, SensorKind::camera, 4);
  EXPECT_EQ(cam.cloud.width, 640);
  EXPECT_EQ(cam.cloud.height, 480);
  EXPECT_EQ(cam.T_world_sensor.size(), 1u);
  // Same seed, same scene for both sensors.
  ASSERT_EQ(cam.scene.boxes.size(), sw.scene.boxes.size());
  for (size_t i = 0; i < sw.scene.boxes.size(); ++i)
    EXPECT_TRUE(
        cam.scene.boxes[i].box.T_world_box.isApprox(sw.scene.boxes[i].box.T_world_box, 0.0));
}

TEST(Scenario3d, DeterministicAndSeedDependent) {
  const Scenario3d a = simulate_scenario(SceneKind::neat, SensorKind::sweep, 9);
  const Scenario3d b = simulate_scenario(SceneKind::neat, SensorKind::sweep, 9);
  const Scenario3d c = simulate_scenario(SceneKind::neat, SensorKind::sweep, 10);
  test::expect_identical_clouds(a.cloud, b.cloud);
  const int differ = test::differing_pixels(a.cloud, c.cloud);
  EXPECT_GT(differ, 1000);
  ASSERT_EQ(a.truth.size(), b.truth.size());
  for (size_t i = 0; i < a.truth.size(); ++i)
    EXPECT_EQ(a.truth[i].visible_fraction, b.truth[i].visible_fraction);
}

TEST(Scenario3d, LabelledPixelsLieOnTheirBox) {
  // Every point labelled as box i (central ray on box i) lies near that box's surface: within
  // the noise, or between surfaces for a mixed pixel at the box's outline.
  const Scenario3d s = simulate_scenario(SceneKind::jumbled, SensorKind::sweep, 2);
  int checked = 0, outside = 0;
  for (size_t k = 0; k < s.cloud.points_mm.size(); ++k) {
    const Vec3& p = s.cloud.points_mm[k];
    if (!OrganizedCloud::valid(p) || s.cloud.label[k] == 0) continue;
    const OrientedBox& box = s.scene.boxes[s.cloud.label[k] - 1].box;
    const Vec3 local = (box.T_world_box.inverse() * p).cwiseAbs() - box.half();
    outside += local.maxCoeff() > 25.0 + 1.0;  // 5 sigma of the 5 mm range noise
    ++checked;
  }
  EXPECT_GT(checked, 5000);
  EXPECT_LT(outside, checked / 50) << "more than the mixed pixels along the outlines";
}

TEST(Scenario3d, VisibleFractionAgreesWithThePixelsOnTheGraspFace) {
  // Two independent computations: truth samples each face and tests line of sight; the camera
  // casts one ray per pixel. With an ideal camera, the pixels landing on a grasp face must cover
  // the face's projected area times its visible fraction.
  Scenario3dConfig cfg;
  cfg.camera.noise_base_mm = cfg.camera.noise_k_per_mm = cfg.camera.disparity_baseline_mm = 0.0;
  cfg.camera.footprint_samples = 1;
  int compared = 0;
  for (std::uint64_t seed = 1; seed <= 3; ++seed) {
    const Scenario3d s = simulate_scenario(SceneKind::jumbled, SensorKind::camera, seed, cfg);
    const CameraSensor cam(cfg.camera);
    for (const BoxTruth& t : s.truth) {
      const Vec3& n = t.grasp_normal_world;
      int on_face = 0;
      for (size_t k = 0; k < s.cloud.points_mm.size(); ++k)
        on_face += s.cloud.label[k] == static_cast<std::uint32_t>(t.index + 1) &&
                   std::abs(n.dot(s.cloud.points_mm[k] - t.grasp_position_world)) < 1e-6;
      // Projected area (pixels) of the grasp face: shoelace over its 4 projected corners.
      const int axis = t.grasp_face / 2, a1 = (axis + 1) % 3, a2 = (axis + 2) % 3;
      const Vec3 h = t.box.half();
      std::vector<Vec2> uv;
      for (const auto& [s1, s2] :
           {std::pair{-1, -1}, std::pair{1, -1}, std::pair{1, 1}, std::pair{-1, 1}}) {
        Vec3 p = Vec3::Zero();
        p[a1] = s1 * h[a1];
        p[a2] = s2 * h[a2];
        uv.push_back(*cam.project(t.grasp_position_world + t.box.T_world_box.linear() * p));
      }
      double area = 0.0;
      for (size_t i = 0; i < 4; ++i)
        area += uv[i].x() * uv[(i + 1) % 4].y() - uv[(i + 1) % 4].x() * uv[i].y();
      const double expected = 0.5 * std::abs(area) * t.grasp_visible_fraction();
      SCOPED_TRACE("seed " + std::to_string(seed) + " box " + std::to_string(t.index));
      if (t.grasp_visible_fraction() == 0.0) {
        EXPECT_LT(on_face, 0.03 * 0.5 * std::abs(area));
      } else if (t.grasp_visible_fraction() >= 0.3) {
        EXPECT_NEAR(on_face / expected, 1.0, 0.1);  // measured within 0.04
        ++compared;
      }
    }
  }
  EXPECT_GT(compared, 10);
}

TEST(Scenario3d, KindNames) {
  for (SensorKind k : {SensorKind::sweep, SensorKind::camera})
    EXPECT_EQ(parse_sensor_kind(to_string(k)), k);
  EXPECT_THROW(parse_sensor_kind("lidar"), std::invalid_argument);
}

}  // namespace
}  // namespace depal::sim
