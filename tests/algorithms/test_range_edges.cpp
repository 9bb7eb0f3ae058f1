#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "depal/algorithms/detect3d.hpp"
#include "depal/algorithms/range_edges.hpp"
#include "depal/sim/camera3d.hpp"
#include "depal/sim/eval3d.hpp"
#include "support/sim_fixtures.hpp"

namespace depal::algo {
namespace {

// A 10 mm grid seen from above: the floor at z = 0 with a block of 200 mm height on it (columns
// 20..39, rows 10..29).
OrganizedCloud block_cloud() {
  OrganizedCloud c;
  c.width = 60;
  c.height = 40;
  for (int r = 0; r < c.height; ++r)
    for (int col = 0; col < c.width; ++col) {
      const bool on_block = col >= 20 && col < 40 && r >= 10 && r < 30;
      c.points_mm.emplace_back(10.0 * col, 10.0 * r, on_block ? 200.0 : 0.0);
    }
  return c;
}

TEST(RangeEdges, JumpEdgesLieOnTheNearSideOfABlocksOutline) {
  RangeEdgeConfig config;
  config.scan.resolution_mm = 1.0;
  config.scan.random_error_mm = 1.0;
  const OrganizedCloud c = block_cloud();
  const RangeEdgeResult r = detect_range_edges(c, config);
  EXPECT_EQ(r.lines_scanned, c.width + c.height);
  int outline = 0;
  for (int row = 0; row < c.height; ++row)
    for (int col = 0; col < c.width; ++col) {
      const std::uint8_t f = r.map.flags[static_cast<size_t>(row * c.width + col)];
      const bool left_right = (col == 20 || col == 39) && row >= 10 && row < 30;
      const bool top_bottom = (row == 10 || row == 29) && col >= 20 && col < 40;
      EXPECT_EQ((f & kRowJump) != 0, left_right) << row << " " << col;
      EXPECT_EQ((f & kColJump) != 0, top_bottom) << row << " " << col;
      outline += (left_right || top_bottom) ? 1 : 0;
    }
  EXPECT_EQ(r.jump_pixels, outline);
  EXPECT_EQ(r.crease_pixels, 0);
}

TEST(RangeEdges, ColumnsOnASecondThreadGiveTheSameResult) {
  for (auto sensor : {sim::SensorKind::sweep, sim::SensorKind::camera}) {
    const sim::Scenario3d s = sim::simulate_scenario(sim::SceneKind::neat, sensor, 5);
    const Detect3dConfig detect = sim::detection_config_for(s);
    RangeEdgeConfig config = detect.edges;
    config.rays = detect.rays_cloud;  // the simulated clouds are z up: cloud = detection frame
    config.parallel = true;
    const RangeEdgeResult a = detect_range_edges(s.cloud, config);
    config.parallel = false;
    const RangeEdgeResult b = detect_range_edges(s.cloud, config);
    EXPECT_GT(a.jump_pixels, 0);
    EXPECT_EQ(a.map.flags, b.map.flags);
    EXPECT_EQ(a.lines_scanned, b.lines_scanned);
    EXPECT_EQ(a.segments, b.segments);
    EXPECT_EQ(a.rejected_points, b.rejected_points);
    EXPECT_EQ(a.jump_pixels, b.jump_pixels);
    EXPECT_EQ(a.crease_pixels, b.crease_pixels);
  }
}

TEST(RangeEdges, ACameraFindsAllFourSidesOfABoxOverTheFarFloor) {
  // A Kinect 2 m above the pallet: the image columns cross the box top (1.7 m), the pallet
  // (2 m) and mostly the floor (3 m), whose noise is three times the box top's. Each profile's
  // noise is taken at its own runs' ranges, so the box's sides along the rows (found scanning
  // the columns) are edges too, not only those along the columns.
  sim::Scene scene;
  scene.pallet.size_mm = Vec2(1500, 700);
  const Vec3 size(400, 300, 300);
  scene.boxes = {test::scene_box(Vec3(-60, 40, 150), size)};
  const sim::CameraSensor camera{sim::CameraConfig{}};
  const OrganizedCloud cloud = camera.capture(scene).cloud;
  RangeEdgeConfig config = Detect3dConfig::camera().edges;
  config.rays = SensorRays::central(camera.config().T_world_camera.translation());
  const RangeEdgeResult r = detect_range_edges(cloud, config);
  // Every side of the top: jump pixels within 8 mm of it in each of its 20 mm bins.
  for (int sd = 0; sd < 4; ++sd) {
    const int axis = sd / 2;
    const double at = (sd & 1 ? 0.5 : -0.5) * size[axis];
    const double half_along = 0.5 * size[1 - axis];
    std::vector<char> bins(static_cast<size_t>(std::floor(2.0 * half_along / 20.0)), 0);
    for (size_t i = 0; i < cloud.points_mm.size(); ++i) {
      if (!(r.map.flags[i] & (kRowJump | kColJump))) continue;
      const Vec3 p = cloud.points_mm[i] - Vec3(-60, 40, 300);
      const double along = p[1 - axis] + half_along;
      if (std::abs(p.z()) > 30.0 || std::abs(p[axis] - at) > 8.0 || along < 0.0 ||
          along >= 20.0 * static_cast<double>(bins.size()))
        continue;
      bins[static_cast<size_t>(along / 20.0)] = 1;
    }
    EXPECT_EQ(std::count(bins.begin(), bins.end(), 1), static_cast<long>(bins.size())) << sd;
  }
}

TEST(RangeEdges, BadInput) {
  OrganizedCloud c = block_cloud();
  c.points_mm.pop_back();
  EXPECT_THROW(detect_range_edges(c, RangeEdgeConfig{}), std::invalid_argument);
}

}  // namespace
}  // namespace depal::algo
