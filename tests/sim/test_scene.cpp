#include <gtest/gtest.h>

#include <random>

#include "depal/geometry/pose.hpp"
#include "depal/sim/scene.hpp"
#include "support/sim_fixtures.hpp"

namespace depal::sim {
namespace {

using test::scene_box;

TEST(SceneOnTop, FlatStackAndNeighbours) {
  Scene s;
  s.boxes.push_back(scene_box(Vec3(0, 0, 90), Vec3(400, 300, 180)));     // 0: base
  s.boxes.push_back(scene_box(Vec3(50, 20, 240), Vec3(300, 200, 120)));  // 1: on 0
  s.boxes.push_back(scene_box(Vec3(402, 0, 90), Vec3(400, 300, 180)));   // 2: beside 0, 2 mm gap
  s.boxes.push_back(scene_box(Vec3(402, 0, 240), Vec3(300, 200, 120)));  // 3: on 2 only
  EXPECT_EQ(s.boxes_on_top_of(0), std::vector<int>({1}));
  EXPECT_TRUE(s.boxes_on_top_of(1).empty());
  EXPECT_EQ(s.boxes_on_top_of(2), std::vector<int>({3}));
  EXPECT_TRUE(s.boxes_on_top_of(3).empty());
  s.boxes[1].present = false;  // picked
  EXPECT_TRUE(s.boxes_on_top_of(0).empty());
}

TEST(SceneOnTop, SliverOverlapAndFloatingBox) {
  Scene s;
  s.boxes.push_back(scene_box(Vec3(0, 0, 90), Vec3(400, 300, 180)));
  // Overlaps box 0's top by only a 12 mm x 10 mm sliver at one corner.
  s.boxes.push_back(scene_box(Vec3(200 + 150 - 12, 150 + 100 - 10, 240), Vec3(300, 200, 120)));
  EXPECT_EQ(s.boxes_on_top_of(0), std::vector<int>({1}));
  // 5 mm above the top (more than the 2 mm tolerance): not resting on it.
  s.boxes[1].box.T_world_box.translation() = Vec3(0, 0, 245);
  EXPECT_TRUE(s.boxes_on_top_of(0).empty());
  EXPECT_EQ(s.boxes_on_top_of(0, 6.0), std::vector<int>({1}));
}

TEST(SceneOnTop, CornerUnderTheMiddleOfABottomEdge) {
  // Box 0's corner (200, 150) lies 6 mm inside the bottom face of box 1 (turned 45 deg), midway
  // between points of any coarse sampling of that face: only an exact test sees the contact.
  Scene s;
  s.boxes.push_back(scene_box(Vec3(0, 0, 90), Vec3(400, 300, 180)));
  const Mat3 R = rot_z(kPi / 4);
  const Vec3 corner_in_box1(-150.0 + 6.0, 12.5, -60.0);
  s.boxes.push_back(scene_box(Vec3::Zero(), Vec3(300, 200, 120), R));
  s.boxes[1].box.T_world_box.translation() = Vec3(200, 150, 180) - R * corner_in_box1;
  EXPECT_EQ(s.boxes_on_top_of(0), std::vector<int>({1}));
}

TEST(SceneOnTop, TiltedBoxRestingOnEdge) {
  Scene s;
  s.boxes.push_back(scene_box(Vec3(0, 0, 90), Vec3(400, 300, 180)));
  const Mat3 R = Eigen::AngleAxisd(deg2rad(5), Vec3::UnitY()).toRotationMatrix();
  SceneBox t = scene_box(Vec3(0, 0, 0), Vec3(300, 200, 120), R);
  double zmin = 1e9;
  for (const Vec3& c : t.box.corners_world()) zmin = std::min(zmin, c.z());
  t.box.T_world_box.translation().z() = 180.0 - zmin;  // lowest edge touches the top
  s.boxes.push_back(t);
  EXPECT_EQ(s.boxes_on_top_of(0), std::vector<int>({1}));
  EXPECT_TRUE(s.boxes_on_top_of(1).empty());
}

TEST(SceneRaycast, MatchesBruteForceIntersection) {
  // Bounding-sphere rejection must not change any result.
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Scene s;
  for (int i = 0; i < 25; ++i)
    s.boxes.push_back(scene_box(Vec3(u(rng) * 500, u(rng) * 250, 100 + u(rng) * 80),
                                Vec3(120, 90, 60), rot_z(u(rng) * kPi)));
  s.boxes[3].present = false;
  int box_hits = 0;
  for (int k = 0; k < 2000; ++k) {
    const Vec3 o(u(rng) * 700, u(rng) * 400, 1500);
    const Vec3 d = Vec3(u(rng) * 0.5, u(rng) * 0.5, -1.0).normalized();
    const auto hit = raycast(s, o, d, 8000.0);
    double best = 1e18;
    int what = kGroundHit;
    for (size_t i = 0; i < s.boxes.size(); ++i) {
      if (!s.boxes[i].present) continue;
      const auto h = intersect_ray(s.boxes[i].box, o, d);
      if (h && h->distance_mm < best) {
        best = h->distance_mm;
        what = static_cast<int>(i);
      }
    }
    const auto hp = intersect_ray(s.pallet_body(), o, d);
    if (hp && hp->distance_mm < best) {
      best = hp->distance_mm;
      what = kPalletHit;
    }
    ASSERT_TRUE(hit.has_value());
    EXPECT_EQ(hit->what, what);
    if (what != kGroundHit) {
      EXPECT_DOUBLE_EQ(hit->distance_mm, best);
    }
    if (what >= 0) ++box_hits;
  }
  EXPECT_GT(box_hits, 50);
}

}  // namespace
}  // namespace depal::sim
