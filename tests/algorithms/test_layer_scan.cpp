#include <gtest/gtest.h>

#include <cmath>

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
    EXPECT_EQ(r.range_mm[k], b.range_mm);
  }
  EXPECT_EQ(r.range_mm.size(), 6u);
}

// The 2 (R + E) = 30 mm smoothness test of the quality stage decides on the measured ranges:
// 10 mm quantised ranges stepping 15 mm per beam on average (1000, 1010, 1030, 1040, 1060, ...)
// put every point's neighbours exactly 30 mm apart, which is smooth; steps of 20 mm (40 mm
// apart) are not. The norms of the same points are 30 mm up to rounding, on either side.
TEST(LayerScan, QuantisedRangeStepOfExactlyTwiceRPlusEIsSmooth) {
  for (const double step : {15.0, 20.0}) {
    PolarScan scan;
    for (int i = 0; i < 41; ++i) {
      Beam b;
      b.angle_rad = deg2rad(-10.0 + 0.5 * i);
      b.range_mm = 1000.0 + 10.0 * std::floor(step * i / 10.0);
      scan.beams.push_back(b);
    }
    for (auto m : {SegmentationMethod::kPaper, SegmentationMethod::kRobust}) {
      const auto r = analyse_layer_scan(scan, LayerScanConfig::for_method(m));
      EXPECT_EQ(r.segmentation.smooth_points, step == 15.0 ? 39 : 0) << step;
    }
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

// The optimised core (cached beam directions, running moments updated by the trimmed points
// only, closed-form 3-point fits) against straightforward references on simulated scans.

TEST(LayerScan, CachedBeamDirectionsGiveExactPointsAcrossScans) {
  const auto sample = sim::simulate_layer_scan(sim::LayerScanSetConfig{}, 5);
  PolarScan shifted = sample.scan;  // other angles, other validity, same beam count
  for (size_t i = 0; i < shifted.beams.size(); ++i) {
    shifted.beams[i].angle_rad += deg2rad(0.1);
    if (i % 7 == 0) shifted.beams[i].range_mm = 0.0;
  }
  PolarScan shorter = sample.scan;
  shorter.beams.resize(shorter.beams.size() / 2);
  const auto cfg = LayerScanConfig::for_method(SegmentationMethod::kRobust);
  ScanLineWorkspace ws;
  LayerScanResult r;
  for (const PolarScan* scan : std::initializer_list<const PolarScan*>{
           &sample.scan, &shifted, &sample.scan, &shorter, &shifted}) {
    analyse_layer_scan(*scan, cfg, ws, r);
    size_t valid = 0;
    for (const Beam& b : scan->beams) valid += b.valid();
    ASSERT_EQ(r.points_sensor.size(), valid);
    for (size_t k = 0; k < r.points_sensor.size(); ++k)
      EXPECT_EQ(r.points_sensor[k],
                scan->beams[static_cast<size_t>(r.beam_index[k])].point_sensor());
  }
}

/// The line of `s` equals the direct least-squares fit of the points `in` (1e-9 mm, mm^2).
void expect_same_line(const ScanLineSegment& s, const std::vector<Vec2>& in) {
  const auto ref = fit_line2(in);
  ASSERT_TRUE(ref);
  EXPECT_NEAR(std::abs(s.line.normal.dot(ref->normal)), 1.0, 1e-12);
  EXPECT_NEAR(std::abs(s.line.offset), std::abs(ref->offset), 1e-9);
  // Mean squared residual: the RMS itself is the square root of rounding noise on exact fits.
  EXPECT_NEAR(s.line.rms * s.line.rms, ref->rms * ref->rms, 1e-9);
  EXPECT_NEAR((s.line.point - ref->point).norm(), 0.0, 1e-9);
}

TEST(LayerScan, StagesMatchDirectReferenceComputations) {
  const auto samples = sim::simulate_layer_scans(sim::LayerScanSetConfig{.seed = 4, .count = 20});
  int robust_checked = 0, robust_segments = 0;
  for (auto method : {SegmentationMethod::kPaper, SegmentationMethod::kRobust}) {
    const auto cfg = LayerScanConfig::for_method(method);
    const ScanLineConfig& sc = cfg.segmentation;
    ScanLineWorkspace ws;
    LayerScanResult r;
    for (const auto& sample : samples) {
      analyse_layer_scan(sample.scan, cfg, ws, r);
      const auto& p = r.points_sensor;
      const ScanLineResult& seg = r.segmentation;
      // Quality, eq. (5): mean RMS of the 3-point least-squares fits over the smooth points
      // (the neighbours' measured ranges differ by at most 2 (R + E)).
      const auto& range = r.range_mm;
      ASSERT_EQ(range.size(), p.size());
      double sum = 0.0;
      int smooth = 0;
      for (size_t k = 1; k + 1 < p.size(); ++k) {
        if (std::abs(range[k + 1] - range[k - 1]) > 2.0 * (sc.resolution_mm + sc.random_error_mm))
          continue;
        const std::vector<Vec2> three{p[k - 1], p[k], p[k + 1]};
        sum += fit_line2(three)->rms;
        ++smooth;
      }
      EXPECT_EQ(seg.smooth_points, smooth);
      EXPECT_NEAR(seg.rho_mm, sum / smooth, 1e-9);
      // Every segment's line is the least-squares fit of its supporting points: all points
      // of its range (paper); the points of its range within the trim distance of its line
      // (robust; when the trimming converged and no rejected point lies that close).
      const double trim = std::max(sc.trim_sigmas * seg.noise_sigma_mm, sc.resolution_mm);
      for (const ScanLineSegment& s : seg.segments) {
        std::vector<Vec2> in;
        for (int i = s.first; i <= s.last; ++i) {
          const Vec2& q = p[static_cast<size_t>(i)];
          if (method == SegmentationMethod::kPaper || std::abs(s.line.signed_distance(q)) <= trim)
            in.push_back(q);
        }
        if (method == SegmentationMethod::kPaper) {
          ASSERT_EQ(static_cast<int>(in.size()), s.support);
          expect_same_line(s, in);
          continue;
        }
        ++robust_segments;
        if (static_cast<int>(in.size()) != s.support) continue;
        ++robust_checked;
        expect_same_line(s, in);
      }
    }
  }
  // The rare exceptions must stay rare, or the check above tests nothing.
  EXPECT_GE(robust_checked, 0.9 * robust_segments) << robust_checked << " of " << robust_segments;
  EXPECT_GT(robust_segments, 50);
}

}  // namespace
}  // namespace depal::algo
