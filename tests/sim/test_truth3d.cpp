#include <gtest/gtest.h>

#include "depal/sim/camera3d.hpp"
#include "depal/sim/scenes3d.hpp"
#include "depal/sim/sweep.hpp"
#include "depal/sim/truth3d.hpp"
#include "support/sim_fixtures.hpp"

namespace depal::sim {
namespace {

using test::scene_box;

ViewpointFn camera_view() {
  auto cam = std::make_shared<CameraSensor>(CameraConfig{});
  return [cam](const Vec3& p) { return cam->viewpoint(p); };
}

ViewpointFn sweep_view() {
  auto sweep = std::make_shared<SweepSensor>(SweepConfig{});
  return [sweep](const Vec3& p) { return sweep->viewpoint(p); };
}

TEST(Truth3d, UnoccludedTopSeenFromAboveAndHiddenFaces) {
  Scene s;
  s.boxes.push_back(scene_box(Vec3(0, 0, 90), Vec3(400, 300, 180)));
  for (const ViewpointFn& view : {camera_view(), sweep_view()}) {
    const auto t = compute_truth(s, view);
    ASSERT_EQ(t.size(), 1u);
    EXPECT_DOUBLE_EQ(t[0].visible_fraction[5], 1.0);  // +z
    EXPECT_DOUBLE_EQ(t[0].visible_fraction[4], 0.0);  // bottom, on the pallet
    // The sensor is above the box's middle: the side faces turn away from it.
    for (int f = 0; f < 4; ++f)
      EXPECT_DOUBLE_EQ(t[0].visible_fraction[static_cast<size_t>(f)], 0.0);
    EXPECT_TRUE(t[0].free());
    EXPECT_EQ(t[0].grasp_face, 5);
    EXPECT_NEAR((t[0].grasp_position_world - Vec3(0, 0, 180)).norm(), 0.0, 1e-9);
    EXPECT_NEAR((t[0].grasp_normal_world - Vec3::UnitZ()).norm(), 0.0, 1e-12);
  }
}

TEST(Truth3d, SideFaceTowardTheCameraIsSeen) {
  Scene s;
  s.boxes.push_back(scene_box(Vec3(500, 0, 90), Vec3(400, 300, 180)));
  const auto t = compute_truth(s, camera_view());
  EXPECT_DOUBLE_EQ(t[0].visible_fraction[0], 1.0);  // -x face, toward the camera at x = 0
  EXPECT_DOUBLE_EQ(t[0].visible_fraction[1], 0.0);
}

TEST(Truth3d, CoveredFaceIsNotSeenAndOnTopFlagged) {
  Scene s;
  s.boxes.push_back(scene_box(Vec3(0, 0, 90), Vec3(400, 300, 180)));
  s.boxes.push_back(scene_box(Vec3(0, 0, 270), Vec3(400, 300, 180)));  // covers box 0 exactly
  s.boxes.push_back(scene_box(Vec3(0, 0, 420), Vec3(200, 300, 120)));  // covers half of box 1
  s.boxes[2].box.T_world_box.translation().x() = -100;
  const auto t = compute_truth(s, camera_view());
  ASSERT_EQ(t.size(), 3u);
  EXPECT_DOUBLE_EQ(t[0].visible_fraction[5], 0.0);
  EXPECT_EQ(t[0].on_top, std::vector<int>({1}));
  EXPECT_EQ(t[1].on_top, std::vector<int>({2}));
  EXPECT_TRUE(t[2].free());
  EXPECT_NEAR(t[1].visible_fraction[5], 0.5, 0.051);  // the +x half of its top
  EXPECT_DOUBLE_EQ(t[2].visible_fraction[5], 1.0);
}

TEST(Truth3d, GraspFaceOfTiltedAndSidewaysBoxes) {
  Scene s;
  const Mat3 sideways = Eigen::AngleAxisd(kPi / 2, Vec3::UnitX()).toRotationMatrix();  // y up
  s.boxes.push_back(scene_box(Vec3(-300, 0, 150), Vec3(400, 300, 180), sideways));
  const Mat3 tilt = Eigen::AngleAxisd(-0.1, Vec3::UnitY()).toRotationMatrix();
  s.boxes.push_back(scene_box(Vec3(300, 0, 120), Vec3(300, 200, 120), tilt));
  const auto t = compute_truth(s, camera_view());
  EXPECT_EQ(t[0].grasp_face, 3);  // +y
  EXPECT_NEAR((t[0].grasp_position_world - Vec3(-300, 0, 300)).norm(), 0.0, 1e-9);
  EXPECT_EQ(t[1].grasp_face, 5);
  EXPECT_NEAR((t[1].grasp_normal_world - tilt.col(2)).norm(), 0.0, 1e-12);
  EXPECT_NEAR((t[1].grasp_position_world - (Vec3(300, 0, 120) + 60.0 * tilt.col(2))).norm(), 0.0,
              1e-9);
}

TEST(Truth3d, FractionsInRangeOnGeneratedScenes) {
  const ViewpointFn view = sweep_view();
  int free_and_visible = 0;
  for (SceneKind k : {SceneKind::jumbled, SceneKind::neat, SceneKind::tight}) {
    const Scene s = generate_scene(k, SceneGenConfig{}, 3);
    const auto truth = compute_truth(s, view);
    ASSERT_EQ(truth.size(), s.boxes.size());
    for (const BoxTruth& t : truth) {
      for (double f : t.visible_fraction) {
        EXPECT_GE(f, 0.0);
        EXPECT_LE(f, 1.0);
      }
      EXPECT_EQ(t.on_top, s.boxes_on_top_of(t.index));
      // A covered box never shows its top fully.
      if (!t.free()) {
        EXPECT_LT(t.grasp_visible_fraction(), 1.0);
      }
      free_and_visible += t.free() && t.grasp_visible_fraction() >= 0.7;
    }
  }
  EXPECT_GT(free_and_visible, 5);
}

TEST(Truth3d, RejectsBadConfig) {
  Scene s;
  s.boxes.push_back(scene_box(Vec3(0, 0, 90), Vec3(400, 300, 180)));
  TruthConfig c;
  c.face_grid = 0;
  EXPECT_THROW(compute_truth(s, camera_view(), c), std::invalid_argument);
}

}  // namespace
}  // namespace depal::sim
