#include <gtest/gtest.h>

#include "depal/cell/cell_motion.hpp"
#include "depal/geometry/pose.hpp"
#include "depal/sim/oracle_perception.hpp"

namespace depal::sim {
namespace {

Scene two_boxes_in_a_row() {
  Scene s;
  for (int i = 0; i < 2; ++i) {
    SceneBox b;
    b.box.size_mm = Vec3(300, 200, 150);
    b.box.T_world_box = make_pose(Vec3(-300.0 + 400.0 * i, 0, 75), Quat::Identity());
    s.boxes.push_back(b);
  }
  return s;
}

TEST(OraclePerception, SeesOnlyConvexCornersInLineOfSight) {
  const auto cfg = cell::CellConfig::paper_setup();
  SimCell c(cfg, two_boxes_in_a_row(), CellTruth::from(cfg));
  // Sensor at mid-height, off the pallet's -x end, looking along +x: box 0 hides box 1.
  Iso3 T_pallet_sensor = Iso3::Identity();
  T_pallet_sensor.translation() = Vec3(-900, 0, 75);
  ASSERT_TRUE(
      c.robot.move_linear(cfg.T_base_pallet * T_pallet_sensor * cfg.T_tool_sensor.inverse()).ok);
  const auto corners = oracle_layer_detector(c.scene, c.line_scanner)(PolarScan{}).corners;
  // On box 0's axis only its -x face shows: no corner. Off the axis, (-x, -y) corners show.
  EXPECT_TRUE(corners.empty());
  T_pallet_sensor.translation() = Vec3(-900, -400, 75);
  ASSERT_TRUE(
      c.robot.move_linear(cfg.T_base_pallet * T_pallet_sensor * cfg.T_tool_sensor.inverse()).ok);
  const auto seen = oracle_layer_detector(c.scene, c.line_scanner)(PolarScan{}).corners;
  ASSERT_EQ(seen.size(), 2u);  // box 0's and box 1's (-x, -y) corners, both in line of sight
  const Vec3 k =
      c.line_scanner.T_pallet_sensor() * Vec3(seen[0].position.x(), seen[0].position.y(), 0);
  EXPECT_NEAR(k.x(), -450, 1e-6);
  EXPECT_NEAR(k.y(), -100, 1e-6);
  EXPECT_NEAR(seen[0].side_length_mm[0] + seen[0].side_length_mm[1], 500, 1e-9);
  // Above the boxes: nothing.
  T_pallet_sensor.translation().z() = 400;
  ASSERT_TRUE(
      c.robot.move_linear(cfg.T_base_pallet * T_pallet_sensor * cfg.T_tool_sensor.inverse()).ok);
  EXPECT_TRUE(oracle_layer_detector(c.scene, c.line_scanner)(PolarScan{}).corners.empty());
}

TEST(OraclePerception, SweepSeesLabelledBoxesOnly) {
  OrganizedCloud cloud;
  cloud.width = 300;
  cloud.height = 1;
  cloud.points_mm.assign(300, Vec3(0, 0, 100));
  cloud.label.assign(300, 0);
  for (int i = 0; i < 250; ++i) cloud.label[static_cast<size_t>(i)] = 2;    // box 1
  for (int i = 250; i < 300; ++i) cloud.label[static_cast<size_t>(i)] = 1;  // box 0: too few
  const Scene s = two_boxes_in_a_row();
  const auto d = oracle_sweep_detector(s)(cloud, cell::SweepView{});
  ASSERT_EQ(d.size(), 1u);
  EXPECT_TRUE(d[0].verified);
  EXPECT_TRUE(d[0].T_pallet_box.isApprox(s.boxes[1].box.T_world_box));
}

}  // namespace
}  // namespace depal::sim
