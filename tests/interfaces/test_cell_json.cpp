#include <gtest/gtest.h>

#include "depal/geometry/pose.hpp"
#include "depal/interfaces/cell_json.hpp"
#include "depal/interfaces/error.hpp"

namespace depal::io {
namespace {

std::string error_of(const std::string& text) {
  try {
    parse_cell_json(text, "CELL.json");
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(CellJson, EmptyFileIsThePaperSetup) {
  const auto c = parse_cell_json("{}", "CELL.json");
  const auto p = cell::CellConfig::paper_setup();
  EXPECT_TRUE(c.T_tool_sensor.isApprox(p.T_tool_sensor));
  EXPECT_EQ(c.pallet_size_mm, Vec2(1100, 600));
  EXPECT_EQ(c.base_height_mm, 1000.0);
  EXPECT_EQ(c.layer_height_mm, 150.0);
  EXPECT_EQ(c.review_moves.size(), 2u);
}

TEST(CellJson, RoundTripOfEveryField) {
  auto c = cell::CellConfig::paper_setup();
  c.T_base_pallet = make_pose(Vec3(1000, 50, 400), Quat(Eigen::AngleAxisd(0.1, Vec3::UnitZ())));
  c.pallet_size_mm = Vec2(1200, 800);
  c.layer_height_mm = 200;
  c.max_heap_height_mm = 1000;
  c.box_size_mm = Vec3(400, 300, 200);
  c.review_moves.pop_back();
  c.workspace.max_mm.z() = 2500;
  c.motion.rot_speed_rad_s = deg2rad(90);
  c.gripper.cup_size_mm = 80;
  c.sweep_step_mm = 5;
  const auto back = parse_cell_json(format_cell_json(c), "CELL.json");
  EXPECT_LT((back.T_base_pallet.matrix() - c.T_base_pallet.matrix()).norm(), 1e-9);
  EXPECT_EQ(back.pallet_size_mm, c.pallet_size_mm);
  EXPECT_EQ(back.layer_height_mm, 200);
  EXPECT_EQ(back.box_size_mm, c.box_size_mm);
  EXPECT_EQ(back.review_moves.size(), 1u);
  EXPECT_EQ(back.workspace.max_mm.z(), 2500);
  EXPECT_NEAR(back.motion.rot_speed_rad_s, deg2rad(90), 1e-12);
  EXPECT_EQ(back.gripper.cup_size_mm, 80);
  EXPECT_EQ(back.sweep_step_mm, 5);
}

TEST(CellJson, BadValuesNameTheField) {
  EXPECT_EQ(error_of(R"({"gripper": {"cup_size_mm": 0}})"),
            "CELL.json: gripper.cup_size_mm: must be > 0");
  EXPECT_EQ(error_of(R"({"robot": {"speed": 1}})"), "CELL.json: robot.speed: unknown field");
  EXPECT_EQ(error_of(R"({"T_tool_sensor": {"position_mm": [1, 2]}})"),
            "CELL.json: T_tool_sensor.position_mm: expected an array of 3 finite numbers");
  EXPECT_EQ(error_of(R"({"box_size_mm": [250, 350, 150]})"),
            "CELL.json: cell: box_size_mm must list L >= W");
  EXPECT_EQ(error_of(R"({"workspace": {"min_mm": [0, 0, 0], "max_mm": [0, 1, 1]}})"),
            "CELL.json: cell: workspace min must be < max");
}

}  // namespace
}  // namespace depal::io
