#include <gtest/gtest.h>

#include "depal/algorithms/layer_scan.hpp"
#include "depal/sim/layer_scene.hpp"

namespace depal::algo {
namespace {

TEST(LayerScan, PointsAndBeamIndexFollowTheValidBeams) {
  PolarScan scan;
  for (int i = 0; i < 10; ++i) {
    Beam b;
    b.angle_rad = deg2rad(-5.0 + i);
    if (i % 3 != 0) b.range_mm = 1000.0 + i;
    scan.beams.push_back(b);
  }
  const auto r = analyse_layer_scan(scan, LayerScanConfig::for_method(SegmentationMethod::kRobust));
  ASSERT_EQ(r.points_sensor.size(), 6u);
  ASSERT_EQ(r.beam_index.size(), 6u);
  for (size_t k = 0; k < r.beam_index.size(); ++k) {
    const Beam& b = scan.beams[static_cast<size_t>(r.beam_index[k])];
    EXPECT_TRUE(b.valid());
    EXPECT_NEAR((r.points_sensor[k] - b.point_sensor()).norm(), 0.0, 1e-9);
  }
}

TEST(LayerScan, ForMethodConfiguresBothStagesAndReuseIsStable) {
  for (auto m : {SegmentationMethod::kPaper, SegmentationMethod::kRobust}) {
    const auto cfg = LayerScanConfig::for_method(m);
    EXPECT_EQ(cfg.segmentation.method, m);
    EXPECT_EQ(cfg.corners.method, m);
    EXPECT_DOUBLE_EQ(cfg.corners.max_jump_mm, 30.0);  // 2 (R + E) of the LMS200
    EXPECT_DOUBLE_EQ(cfg.segmentation.split_floor_errors, 2.0);
  }
  const auto sample = sim::simulate_layer_scan(sim::LayerScanSetConfig{}, 3);
  const auto cfg = LayerScanConfig::for_method(SegmentationMethod::kRobust);
  ScanLineWorkspace ws;
  LayerScanResult a, b;
  analyse_layer_scan(sample.scan, cfg, ws, a);
  analyse_layer_scan(sample.scan, cfg, ws, b);
  ASSERT_EQ(a.corners.size(), b.corners.size());
  for (size_t i = 0; i < a.corners.size(); ++i)
    EXPECT_EQ(a.corners[i].position, b.corners[i].position);
  EXPECT_GE(a.total_us, 0.0);
  EXPECT_GE(a.corners_us, 0.0);
}

}  // namespace
}  // namespace depal::algo
