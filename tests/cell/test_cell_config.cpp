#include <gtest/gtest.h>

#include "depal/cell/cell_config.hpp"
#include "depal/cell/cell_motion.hpp"

namespace depal::cell {
namespace {

TEST(CellConfig, PaperSetupIsValidAndReachesThePallet) {
  const CellConfig c = CellConfig::paper_setup();
  EXPECT_NO_THROW(c.validate());
  EXPECT_EQ(c.pallet_size_mm, Vec2(1100, 600));
  EXPECT_EQ(c.base_height_mm, 1000.0);
  EXPECT_EQ(c.layer_height_mm, 150.0);
  EXPECT_EQ(c.review_moves.size(), 2u);
  // Sensor z points opposite to the tool z: up while the cup points down.
  EXPECT_NEAR((c.T_tool_sensor.linear().col(2) + Vec3::UnitZ()).norm(), 0.0, 1e-12);
  // Every pallet corner at every layer height and the place pose are in the workspace.
  for (double x : {-550.0, 550.0})
    for (double y : {-300.0, 300.0})
      for (double z = 0.0; z <= c.max_heap_height_mm + c.approach_mm; z += 50.0)
        EXPECT_TRUE(c.workspace.contains(c.T_base_pallet * Vec3(x, y, z)))
            << x << " " << y << " " << z;
  EXPECT_TRUE(c.workspace.contains((c.T_base_pallet * c.T_pallet_place).translation()));
}

TEST(CellConfig, ValidateNamesTheBadField) {
  const auto message = [](auto mutate) {
    CellConfig c = CellConfig::paper_setup();
    mutate(c);
    try {
      c.validate();
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_NE(message([](CellConfig& c) { c.layer_height_mm = 0; }).find("layer_height_mm"),
            std::string::npos);
  EXPECT_NE(message([](CellConfig& c) { c.box_size_mm = Vec3(200, 300, 100); }).find("L >= W"),
            std::string::npos);
  EXPECT_NE(
      message([](CellConfig& c) { c.gripper.vacuum_threshold_kpa = 90; }).find("vacuum_threshold"),
      std::string::npos);
  EXPECT_NE(message([](CellConfig& c) { c.motion.accel_mm_s2 = -1; }).find("accelerations"),
            std::string::npos);
}

TEST(Workspace, ContainsIsInclusiveBox) {
  Workspace w;
  w.min_mm = Vec3(0, 0, 0);
  w.max_mm = Vec3(1, 2, 3);
  EXPECT_TRUE(w.contains(Vec3(0, 0, 0)));
  EXPECT_TRUE(w.contains(Vec3(1, 2, 3)));
  EXPECT_FALSE(w.contains(Vec3(1.01, 1, 1)));
  EXPECT_FALSE(w.contains(Vec3(0.5, -0.01, 1)));
}

}  // namespace
}  // namespace depal::cell
