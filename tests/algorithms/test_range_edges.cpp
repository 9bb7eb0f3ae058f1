#include <gtest/gtest.h>

#include "depal/algorithms/detect3d.hpp"
#include "depal/algorithms/range_edges.hpp"
#include "depal/sim/eval3d.hpp"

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

TEST(RangeEdges, BadInput) {
  OrganizedCloud c = block_cloud();
  c.points_mm.pop_back();
  EXPECT_THROW(detect_range_edges(c, RangeEdgeConfig{}), std::invalid_argument);
}

}  // namespace
}  // namespace depal::algo
