#include <gtest/gtest.h>

#include "depal/geometry/box_overlap.hpp"
#include "depal/geometry/pose.hpp"
#include "depal/sim/layer_scene.hpp"
#include "support/sim_fixtures.hpp"

namespace depal::sim {
namespace {

TEST(LayerScene, SamplesAreDeterministicAndIndependentOfCount) {
  LayerScanSetConfig a;
  a.count = 3;
  LayerScanSetConfig b = a;
  b.count = 10;
  const auto sa = simulate_layer_scans(a);
  const auto sb = simulate_layer_scans(b);
  for (size_t i = 0; i < sa.size(); ++i) {
    ASSERT_EQ(sa[i].scan.beams.size(), sb[i].scan.beams.size());
    for (size_t k = 0; k < sa[i].scan.beams.size(); ++k) {
      EXPECT_EQ(sa[i].scan.beams[k].valid(), sb[i].scan.beams[k].valid());
      if (sa[i].scan.beams[k].valid()) {
        EXPECT_EQ(sa[i].scan.beams[k].range_mm, sb[i].scan.beams[k].range_mm);
      }
    }
    ASSERT_EQ(sa[i].corners.size(), sb[i].corners.size());
    for (size_t k = 0; k < sa[i].corners.size(); ++k)
      EXPECT_EQ(sa[i].corners[k].position_sensor, sb[i].corners[k].position_sensor);
  }
  LayerScanSetConfig other = a;
  other.seed = 2;
  EXPECT_NE(simulate_layer_scan(other, 0).pallet.box_size_mm, sa[0].pallet.box_size_mm);
}

TEST(LayerScene, PalletBoxesLieOnThePalletWithoutOverlap) {
  for (auto pattern : {LayerPattern::kGrid, LayerPattern::kScattered}) {
    LayeredPalletConfig c;
    c.pattern = pattern;
    c.layers = 3;
    c.top_removed_fraction = 0.0;
    int top = -1;
    const Scene s = make_layered_pallet(c, 7, &top);
    ASSERT_GT(top, 0);
    ASSERT_LT(top, static_cast<int>(s.boxes.size()));
    for (size_t i = 0; i < s.boxes.size(); ++i) {
      const OrientedBox& b = s.boxes[i].box;
      for (const Vec3& p : b.corners_world()) {
        EXPECT_LE(std::abs(p.x()), 0.5 * c.pallet.size_mm.x() + 1e-6);
        EXPECT_LE(std::abs(p.y()), 0.5 * c.pallet.size_mm.y() + 1e-6);
      }
      // Layer k has its centre at (k + 1/2) H.
      const double k = b.centre().z() / c.box_size_mm.z() - 0.5;
      EXPECT_NEAR(k, std::round(k), 1e-9);
      for (size_t j = 0; j < i; ++j)
        EXPECT_FALSE(boxes_overlap(b, s.boxes[j].box, 0.01)) << i << " " << j;
    }
  }
}

TEST(LayerScene, SensorPoseOfThePaper) {
  const Pallet p;
  const Iso3 T = layer_sensor_pose(p, 0, 300.0, 0.0, 225.0);
  EXPECT_NEAR(T.translation().z(), 225.0, 1e-9);
  const Vec2 corner(0.5 * p.size_mm.x(), 0.5 * p.size_mm.y());
  EXPECT_NEAR((T.translation().head<2>() - corner).norm(), 300.0, 1e-9);
  // x_s looks at the corner; y_s is at 45 deg to the pallet sides; the plane is horizontal.
  const Vec3 xs = T.linear().col(0), ys = T.linear().col(1);
  EXPECT_NEAR(xs.head<2>().dot((corner - T.translation().head<2>()).normalized()), 1.0, 1e-12);
  EXPECT_NEAR(std::abs(ys.x()), std::sqrt(0.5), 1e-12);
  EXPECT_NEAR(T.linear().col(2).z(), 1.0, 1e-12);
}

/// A 300 x 200 x 150 box at the origin, and a sensor 600 mm outside its (+x, +y) corner on the
/// bisector, looking at it, in the box's mid plane.
Scene one_box() {
  Scene s;
  s.boxes.push_back(test::scene_box(Vec3(0, 0, 75), Vec3(300, 200, 150)));
  return s;
}

Iso3 facing_one_box() {
  Iso3 T = Iso3::Identity();
  T.linear() = rot_z(deg2rad(-135.0));
  T.translation() = Vec3(150, 100, 75) + 600.0 * Vec3(1, 1, 0).normalized();
  return T;
}

TEST(LayerScene, VisibleCornersOfOneBoxAndOcclusion) {
  Scene s = one_box();
  const Iso3 T = facing_one_box();
  const LmsConfig lms;
  auto corners = visible_corners(s, 0, 1, T, lms);
  ASSERT_EQ(corners.size(), 1u);  // only the convex corner facing the sensor
  const TruthCorner& c = corners[0];
  EXPECT_NEAR((c.position_sensor - Vec2(600, 0)).norm(), 0.0, 1e-9);
  EXPECT_NEAR(std::max(c.visible_mm[0], c.visible_mm[1]), 300.0, 1.0);
  EXPECT_NEAR(std::min(c.visible_mm[0], c.visible_mm[1]), 200.0, 1.0);
  // Seen up to the last observing beam: within one beam spacing (< 5 mm here) of the end.
  for (size_t k = 0; k < 2; ++k) {
    EXPECT_LE(c.seen_mm[k], c.visible_mm[k]);
    EXPECT_GT(c.seen_mm[k], c.visible_mm[k] - 5.0);
  }
  EXPECT_GT(c.min_beams(), 30);
  const double a = rad2deg(c.side_rad[0]), d = rad2deg(c.side_rad[1]);
  EXPECT_NEAR(std::abs(a), 45.0, 1e-9);
  EXPECT_NEAR(a + d, 0.0, 1e-9);
  // A post in front hides part of one side.
  SceneBox post;
  post.box.size_mm = Vec3(20, 20, 400);
  const Vec3 on_side = Vec3(150, 100, 75) + Vec3(-150, 0, 0);  // midpoint of the 300 mm side
  post.box.T_world_box.translation() = 0.5 * (on_side + T.translation());
  s.boxes.push_back(post);
  corners = visible_corners(s, 0, 1, T, lms);
  ASSERT_EQ(corners.size(), 1u);
  EXPECT_LT(std::max(corners[0].seen_mm[0], corners[0].seen_mm[1]), 220.0);
}

TEST(LayerScene, SeenSidesCountOnlyCleanReturns) {
  Scene s = one_box();
  const Iso3 T = facing_one_box();
  LmsConfig lms;
  lms.beam_divergence_deg = 1.0;  // a footprint of 4 beam steps: the last beams straddle the end
  const auto alone = visible_corners(s, 0, 1, T, lms);
  ASSERT_EQ(alone.size(), 1u);
  // A wall behind the box: the beams straddling the box's outline are mixed pixels and observe
  // nothing, so each side is seen shorter, by about two beam spacings (< 20 mm here).
  SceneBox wall;
  wall.box.size_mm = Vec3(50, 3000, 400);
  wall.box.T_world_box.linear() = rot_z(deg2rad(45.0));
  wall.box.T_world_box.translation() = Vec3(-400, -400, 75);
  s.boxes.push_back(wall);
  const auto walled = visible_corners(s, 0, 1, T, lms);
  ASSERT_EQ(walled.size(), 1u);
  for (size_t k = 0; k < 2; ++k) {
    EXPECT_DOUBLE_EQ(walled[0].visible_mm[k], alone[0].visible_mm[k]);
    EXPECT_LT(walled[0].seen_mm[k], alone[0].seen_mm[k]);
    EXPECT_GT(walled[0].seen_mm[k], alone[0].seen_mm[k] - 20.0);
    EXPECT_LT(walled[0].beams[k], alone[0].beams[k]);
  }
  // Beams without a return observe nothing.
  LmsScanner scanner(lms);
  PolarScan scan = scanner.scan(s, T);
  const auto with_scan = visible_corners(s, 0, 1, T, lms, &scan);
  EXPECT_EQ(with_scan[0].beams, walled[0].beams);
  for (auto& beam : scan.beams) beam.range_mm = std::nan("");
  const auto dark = visible_corners(s, 0, 1, T, lms, &scan);
  ASSERT_EQ(dark.size(), 1u);
  EXPECT_EQ(dark[0].min_beams(), 0);
  EXPECT_EQ(dark[0].min_seen_mm(), 0.0);
  scan.beams.pop_back();
  EXPECT_THROW(visible_corners(s, 0, 1, T, lms, &scan), std::invalid_argument);
}

TEST(LayerScene, NeverThePapersBoxSizes) {
  EXPECT_TRUE(is_paper_box_size(Vec3(250, 350, 150)));
  EXPECT_TRUE(is_paper_box_size(Vec3(70, 273, 215)));
  EXPECT_TRUE(is_paper_box_size(Vec3(352, 229, 148)));
  EXPECT_FALSE(is_paper_box_size(Vec3(320, 240, 120)));
  LayerScanSetConfig c;
  for (int i = 0; i < 40; ++i) {
    const auto s = simulate_layer_scan(c, i);
    EXPECT_FALSE(is_paper_box_size(s.pallet.box_size_mm));
    // The scan plane is at the top layer's mid height.
    EXPECT_NEAR(s.T_world_sensor.translation().z(),
                (s.pallet.layers - 0.5) * s.pallet.box_size_mm.z(), 1e-9);
  }
}

TEST(LayerScene, RejectsBadConfig) {
  LayeredPalletConfig c;
  c.layers = 0;
  EXPECT_THROW(make_layered_pallet(c, 1), std::invalid_argument);
  c = LayeredPalletConfig{};
  c.gap_max_mm = 0.5 * c.gap_min_mm;
  EXPECT_THROW(make_layered_pallet(c, 1), std::invalid_argument);
}

}  // namespace
}  // namespace depal::sim
