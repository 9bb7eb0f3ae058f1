#include <gtest/gtest.h>

#include "depal/geometry/pose.hpp"
#include "depal/interfaces/error.hpp"
#include "depal/interfaces/scene_json.hpp"

namespace depal::io {
namespace {

std::string error_of(const std::string& text) {
  try {
    parse_scene_json(text, "SCENE.json");
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(SceneJson, RoundTripKeepsPresentBoxes) {
  sim::Scene s;
  s.pallet.size_mm = Vec2(1200, 800);
  s.pallet.base_height_mm = 140;
  for (int i = 0; i < 3; ++i) {
    sim::SceneBox b;
    b.box.size_mm = Vec3(300 + i, 200, 150);
    b.box.T_world_box =
        make_pose(Vec3(10.0 * i, -5, 75), Quat(Eigen::AngleAxisd(0.3 * i, Vec3::UnitZ())));
    b.model = i == 1 ? "tray" : "";
    b.present = i != 2;
    s.boxes.push_back(b);
  }
  const auto back = parse_scene_json(format_scene_json(s), "SCENE.json");
  EXPECT_EQ(back.pallet.size_mm, s.pallet.size_mm);
  EXPECT_EQ(back.pallet.base_height_mm, 140);
  ASSERT_EQ(back.boxes.size(), 2u);
  for (size_t i = 0; i < 2; ++i) {
    EXPECT_LT((back.boxes[i].box.T_world_box.matrix() - s.boxes[i].box.T_world_box.matrix()).norm(),
              1e-12);
    EXPECT_EQ(back.boxes[i].box.size_mm, s.boxes[i].box.size_mm);
    EXPECT_EQ(back.boxes[i].model, s.boxes[i].model);
  }
}

TEST(SceneJson, DefaultsAndTheIssueFormat) {
  const auto s = parse_scene_json(
      R"({"pallet": {"size_mm": [1100, 600], "base_height_mm": 1000},
          "boxes": [{"size_mm": [350, 250, 150], "position_mm": [0, 0, 75],
                     "quaternion_wxyz": [1, 0, 0, 0]},
                    {"size_mm": [350, 250, 150], "position_mm": [0, 0, 225]}]})",
      "SCENE.json");
  ASSERT_EQ(s.boxes.size(), 2u);
  EXPECT_TRUE(s.boxes[1].box.T_world_box.linear().isIdentity());
  EXPECT_EQ(parse_scene_json("{}", "SCENE.json").boxes.size(), 0u);
}

TEST(SceneJson, BadInputNamesTheField) {
  EXPECT_EQ(error_of(R"({"boxes": [{"size_mm": [1, 2], "position_mm": [0, 0, 0]}]})"),
            "SCENE.json: boxes[0].size_mm: expected an array of 3 finite numbers");
  EXPECT_EQ(error_of(R"({"boxes": [{"size_mm": [1, 2, -3], "position_mm": [0, 0, 0]}]})"),
            "SCENE.json: boxes[0].size_mm: must be > 0");
  EXPECT_EQ(error_of(R"({"boxes": [{"size_mm": [1, 2, 3]}]})"),
            "SCENE.json: boxes[0].position_mm: missing");
  EXPECT_EQ(
      error_of(
          R"({"boxes": [{"size_mm": [1, 2, 3], "position_mm": [0, 0, 0], "quaternion_wxyz": [0, 0, 0, 0]}]})"),
      "SCENE.json: boxes[0].quaternion_wxyz: zero or invalid quaternion");
  EXPECT_EQ(error_of(R"({"pallet": {"size_mm": [0, 600]}})"),
            "SCENE.json: pallet.size_mm: must be > 0");
  EXPECT_EQ(error_of(R"({"pallets": {}})"), "SCENE.json: pallets: unknown field");
  EXPECT_EQ(error_of(R"({"boxes": 3})"), "SCENE.json: boxes: expected an array");
  EXPECT_EQ(error_of("[1, 2").rfind("SCENE.json:1: invalid JSON", 0), 0u);
}

}  // namespace
}  // namespace depal::io
