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

TEST(Scenario3d, KindNames) {
  for (SensorKind k : {SensorKind::sweep, SensorKind::camera})
    EXPECT_EQ(parse_sensor_kind(to_string(k)), k);
  EXPECT_THROW(parse_sensor_kind("lidar"), std::invalid_argument);
}

}  // namespace
}  // namespace depal::sim
