#include <gtest/gtest.h>

#include "depal/geometry/pose.hpp"
#include "depal/interfaces/truth_json.hpp"

namespace depal::io {
namespace {

TEST(TruthJson, EveryBoxWithPoseGraspAndVisibility) {
  const sim::Scenario3d s =
      sim::simulate_scenario(sim::SceneKind::jumbled, sim::SensorKind::camera, 5);
  const nlohmann::json e = scenario_truth_json(s, "a.pcd");
  EXPECT_EQ(e.at("file"), "a.pcd");
  EXPECT_EQ(e.at("scene"), "jumbled");
  EXPECT_EQ(e.at("sensor"), "camera");
  EXPECT_EQ(e.at("width"), 640);
  EXPECT_EQ(e.at("camera").at("cx"), 319.5);
  ASSERT_EQ(e.at("boxes").size(), s.truth.size());
  for (size_t i = 0; i < s.truth.size(); ++i) {
    const auto& b = e.at("boxes")[i];
    const sim::BoxTruth& t = s.truth[i];
    EXPECT_EQ(b.at("label"), t.index + 1);
    EXPECT_EQ(b.at("model"), t.model);
    const auto q = b.at("quaternion_wxyz").get<std::vector<double>>();
    const Mat3 R = Quat(q[0], q[1], q[2], q[3]).toRotationMatrix();
    EXPECT_LT(rad2deg(rotation_angle_between(R, t.box.T_world_box.linear())), 1e-9);
    EXPECT_EQ(b.at("free"), t.on_top.empty());
    EXPECT_EQ(b.at("on_top").get<std::vector<int>>(), t.on_top);
    EXPECT_EQ(b.at("visible_fraction").at("+z"), t.visible_fraction[5]);
    EXPECT_EQ(b.at("grasp").at("face"), sim::kFaceNames[static_cast<size_t>(t.grasp_face)]);
    EXPECT_EQ(b.at("tilt_deg").get<double>() > 0.5, !sim::is_untilted(t.box));
  }
  const auto doc = nlohmann::json::parse(format_truth_json({e}));
  EXPECT_EQ(doc.at("units").at("angle"), "deg");
  EXPECT_EQ(doc.at("clouds").size(), 1u);
}

}  // namespace
}  // namespace depal::io
