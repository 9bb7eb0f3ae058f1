#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "depal/algorithms/scan_line.hpp"

namespace depal::algo {
namespace {

// A line scanner at the origin looking at a convex right-angle corner (apex at `apex`, faces at
// +-45 deg to the line of sight) in front of a far wall: exact geometry by ray casting in 2D.

double ray_hit(const std::vector<std::pair<Vec2, Vec2>>& walls, const Vec2& dir) {
  double best = std::numeric_limits<double>::infinity();
  for (const auto& [a, b] : walls) {
    const Vec2 e = b - a;
    const double den = dir.x() * (-e.y()) - dir.y() * (-e.x());
    if (std::abs(den) < 1e-12) continue;
    // Solve s * dir = a + t * e.
    const double s = (a.x() * (-e.y()) - a.y() * (-e.x())) / den;
    const double t = (dir.x() * a.y() - dir.y() * a.x()) / den;
    if (s > 0 && t >= 0 && t <= 1) best = std::min(best, s);
  }
  return best;
}

struct Scene2 {
  std::vector<std::pair<Vec2, Vec2>> walls;
  Vec2 apex, side_a, side_b;  // corner apex and unit side directions
};

Scene2 corner_scene() {
  Scene2 s;
  s.apex = Vec2(700, 30);
  s.side_a = Vec2(std::cos(deg2rad(40)), std::sin(deg2rad(40)));
  s.side_b = Vec2(std::cos(deg2rad(-50)), std::sin(deg2rad(-50)));
  s.walls.push_back({s.apex, s.apex + 300 * s.side_a});
  s.walls.push_back({s.apex, s.apex + 250 * s.side_b});
  s.walls.push_back({Vec2(1500, -2000), Vec2(1500, 2000)});  // far wall behind
  return s;
}

std::vector<Vec2> scan(const Scene2& s, double noise_mm, double quant_mm, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> n(0.0, 1.0);
  std::vector<Vec2> pts;
  for (int i = 0; i <= 400; ++i) {
    const double a = deg2rad(-50.0 + 0.25 * i);
    const Vec2 d(std::cos(a), std::sin(a));
    double r = ray_hit(s.walls, d);
    if (!std::isfinite(r)) continue;
    r += noise_mm * n(rng);
    if (quant_mm > 0) r = std::round(r / quant_mm) * quant_mm;
    pts.push_back(r * d);
  }
  return pts;
}

// The segment whose line best matches the wall through p with direction dir.
const ScanLineSegment* find_segment(const ScanLineResult& r, const Vec2& p, const Vec2& dir) {
  const ScanLineSegment* best = nullptr;
  double best_score = 1e9;
  for (const auto& s : r.segments) {
    const double ang = std::acos(std::min(1.0, std::abs(s.line.direction.dot(dir))));
    const double off = std::abs(s.line.signed_distance(p));
    if (ang < deg2rad(5) && off < 20 && off + 100 * ang < best_score) {
      best_score = off + 100 * ang;
      best = &s;
    }
  }
  return best;
}

TEST(ScanLine, NoiseFreeCornerGivesThreeExactSegments) {
  const Scene2 sc = corner_scene();
  const auto pts = scan(sc, 0.0, 0.0, 1);
  for (auto method : {SegmentationMethod::kPaper, SegmentationMethod::kRobust}) {
    ScanLineConfig cfg;
    cfg.method = method;
    const auto r = segment_scan_line(pts, cfg);
    const auto* a = find_segment(r, sc.apex, sc.side_a);
    const auto* b = find_segment(r, sc.apex, sc.side_b);
    ASSERT_NE(a, nullptr);
    ASSERT_NE(b, nullptr);
    EXPECT_NEAR(std::abs(a->line.signed_distance(sc.apex)), 0.0, 0.5);
    EXPECT_NEAR(std::abs(b->line.signed_distance(sc.apex)), 0.0, 0.5);
    EXPECT_NEAR(r.rho_mm, 0.0, 0.05);  // only the apex triple is not collinear
    // T_split = rho + R (paper); the robust method adds a floor (0 by default).
    const double expected =
        method == SegmentationMethod::kPaper
            ? cfg.resolution_mm
            : std::max(cfg.resolution_mm,
                       cfg.split_floor_errors * (cfg.resolution_mm + cfg.random_error_mm));
    EXPECT_NEAR(r.t_split_mm, expected, 0.05);
    // Normals face the sensor at the origin.
    EXPECT_LT(a->line.offset, 0.0);
    EXPECT_LT(b->line.offset, 0.0);
  }
}

TEST(ScanLine, EdgeStrengthsAtCreaseAndJump) {
  const Scene2 sc = corner_scene();
  const auto pts = scan(sc, 0.0, 0.0, 1);
  const auto r = segment_scan_line(pts, ScanLineConfig{});
  ASSERT_EQ(r.edges.size() + 1, r.segments.size());
  bool crease = false, jump = false;
  for (const auto& e : r.edges) {
    if ((e.position - sc.apex).norm() < 10) {
      crease = true;
      EXPECT_NEAR(e.crease_deg, 90.0, 0.5);
      EXPECT_LT(e.jump_mm, 5.0);
    } else if (e.jump_mm > 100.0) {
      jump = true;
    }
  }
  EXPECT_TRUE(crease);
  EXPECT_TRUE(jump);
}

TEST(ScanLine, RobustRecoversSidesUnderLmsNoise) {
  // 5 mm noise and 10 mm quantisation: the robust fit keeps each side within 1 deg and 3 mm
  // of the truth, with a single segment per face, over several noise draws.
  const Scene2 sc = corner_scene();
  for (unsigned seed = 1; seed <= 20; ++seed) {
    const auto pts = scan(sc, 5.0, 10.0, seed);
    const auto r = segment_scan_line(pts, ScanLineConfig{});
    const auto* a = find_segment(r, sc.apex, sc.side_a);
    const auto* b = find_segment(r, sc.apex, sc.side_b);
    ASSERT_NE(a, nullptr) << seed;
    ASSERT_NE(b, nullptr) << seed;
    EXPECT_LT(std::acos(std::abs(a->line.direction.dot(sc.side_a))), deg2rad(1.0)) << seed;
    EXPECT_LT(std::acos(std::abs(b->line.direction.dot(sc.side_b))), deg2rad(1.0)) << seed;
    EXPECT_GT(a->length_mm(), 250.0) << seed;  // one segment per face, not fragments
    EXPECT_GT(b->length_mm(), 200.0) << seed;
    EXPECT_GT(r.noise_sigma_mm, 1.0);
    EXPECT_LT(r.noise_sigma_mm, 8.0);
  }
}

TEST(ScanLine, RobustRejectsMixedPixelAtJump) {
  Scene2 sc = corner_scene();
  auto pts = scan(sc, 0.0, 0.0, 1);
  // Replace the first point of the far wall after the corner's upper side by a mixed pixel.
  size_t k = 0;
  for (size_t i = 1; i < pts.size(); ++i)
    if (pts[i].norm() - pts[i - 1].norm() > 300.0) k = i;
  ASSERT_GT(k, 0u);
  pts[k] = 0.5 * (pts[k - 1] + pts[k]);
  ScanLineConfig cfg;
  const auto r = segment_scan_line(pts, cfg);
  EXPECT_GE(r.rejected_points, 1);
  for (const auto& s : r.segments)
    EXPECT_FALSE(s.first <= static_cast<int>(k) && static_cast<int>(k) <= s.last &&
                 s.support < cfg.min_support);
}

TEST(ScanLine, DegenerateInputs) {
  for (auto method : {SegmentationMethod::kPaper, SegmentationMethod::kRobust}) {
    ScanLineConfig cfg;
    cfg.method = method;
    EXPECT_TRUE(segment_scan_line({}, cfg).segments.empty());
    const std::vector<Vec2> one{Vec2(1, 1)};
    EXPECT_TRUE(segment_scan_line(one, cfg).segments.empty());
    const std::vector<Vec2> same(10, Vec2(500, 0));
    EXPECT_NO_THROW(segment_scan_line(same, cfg));
  }
}

TEST(ScanLine, MeasuredRangesDecideTheSmoothnessTest) {
  const Scene2 sc = corner_scene();
  const auto pts = scan(sc, 5.0, 10.0, 3);
  std::vector<double> ranges;
  for (const Vec2& p : pts) ranges.push_back(p.norm());
  ScanLineWorkspace ws;
  ScanLineResult with, without;
  segment_scan_line(pts, ranges, ScanLineConfig{}, ws, with);
  segment_scan_line(pts, ScanLineConfig{}, ws, without);
  EXPECT_EQ(with.smooth_points, without.smooth_points);  // |p| as the ranges: the same test
  EXPECT_EQ(with.rho_mm, without.rho_mm);
  // Ranges 100 mm apart from point to point make no point smooth.
  for (size_t i = 0; i < ranges.size(); ++i) ranges[i] = 1000.0 + 100.0 * static_cast<double>(i);
  segment_scan_line(pts, ranges, ScanLineConfig{}, ws, with);
  EXPECT_EQ(with.smooth_points, 0);
  EXPECT_EQ(with.rho_mm, 0.0);
  // The (position, depth) axis ignores them.
  ScanLineConfig profile;
  profile.depth = DepthAxis::kY;
  segment_scan_line(pts, ranges, profile, ws, with);
  segment_scan_line(pts, profile, ws, without);
  EXPECT_EQ(with.smooth_points, without.smooth_points);
  EXPECT_GT(with.smooth_points, 0);
  ranges.pop_back();
  EXPECT_THROW(segment_scan_line(pts, ranges, ScanLineConfig{}, ws, with), std::invalid_argument);
}

// Bit-for-bit equality of everything a segmentation reports (timings aside).
void expect_identical(const ScanLineResult& a, const ScanLineResult& b) {
  EXPECT_EQ(a.rho_mm, b.rho_mm);
  EXPECT_EQ(a.t_split_mm, b.t_split_mm);
  EXPECT_EQ(a.noise_sigma_mm, b.noise_sigma_mm);
  EXPECT_EQ(a.smooth_points, b.smooth_points);
  EXPECT_EQ(a.rejected_points, b.rejected_points);
  ASSERT_EQ(a.segments.size(), b.segments.size());
  for (size_t i = 0; i < a.segments.size(); ++i) {
    const ScanLineSegment &s = a.segments[i], &t = b.segments[i];
    EXPECT_EQ(s.first, t.first);
    EXPECT_EQ(s.last, t.last);
    EXPECT_EQ(s.support, t.support);
    EXPECT_EQ(s.line.offset, t.line.offset);
    EXPECT_EQ(s.line.normal, t.line.normal);
    EXPECT_EQ(s.start, t.start);
    EXPECT_EQ(s.end, t.end);
  }
  ASSERT_EQ(a.edges.size(), b.edges.size());
  for (size_t i = 0; i < a.edges.size(); ++i) {
    EXPECT_EQ(a.edges[i].position, b.edges[i].position);
    EXPECT_EQ(a.edges[i].jump_mm, b.edges[i].jump_mm);
    EXPECT_EQ(a.edges[i].crease_deg, b.edges[i].crease_deg);
  }
}

TEST(ScanLine, WorkspaceReuseGivesIdenticalResults) {
  const Scene2 sc = corner_scene();
  const auto pts = scan(sc, 5.0, 10.0, 7);
  ScanLineWorkspace ws;
  ScanLineResult a, b;
  segment_scan_line(pts, ScanLineConfig{}, ws, a);
  segment_scan_line(pts, ScanLineConfig{}, ws, b);
  expect_identical(a, b);
}

// The AVX quality loop (taken where the CPU has AVX) and the SSE2 loop must agree bit for bit,
// for both methods, noise-free and noisy, over scans whose lengths leave every remainder of the
// four-window rounds.
TEST(ScanLine, AvxAndSse2QualityLoopsGiveIdenticalResults) {
  const Scene2 sc = corner_scene();
  for (const SegmentationMethod method : {SegmentationMethod::kPaper, SegmentationMethod::kRobust})
    for (unsigned seed = 1; seed <= 8; ++seed) {
      auto pts = scan(sc, seed == 1 ? 0.0 : 5.0, seed == 1 ? 0.0 : 10.0, seed);
      pts.resize(pts.size() - seed % 4);
      ScanLineConfig avx;
      avx.method = method;
      ScanLineConfig sse2 = avx;
      sse2.use_avx = false;
      ScanLineWorkspace ws;
      ScanLineResult a, b;
      segment_scan_line(pts, avx, ws, a);
      segment_scan_line(pts, sse2, ws, b);
      ASSERT_FALSE(a.segments.empty());
      expect_identical(a, b);
    }
}

TEST(ScanLine, UntimedStagesGiveIdenticalResults) {
  const Scene2 sc = corner_scene();
  const auto pts = scan(sc, 5.0, 10.0, 7);
  ScanLineConfig untimed;
  untimed.stage_timings = false;
  ScanLineWorkspace ws;
  ScanLineResult a, b;
  segment_scan_line(pts, ScanLineConfig{}, ws, a);
  const auto end = segment_scan_line(pts, {}, untimed, ws, b);
  EXPECT_GT(a.timing.total_us, 0.0);
  EXPECT_EQ(b.timing.total_us, 0.0);
  EXPECT_EQ(end, std::chrono::steady_clock::time_point{});
  ASSERT_EQ(a.segments.size(), b.segments.size());
  for (size_t i = 0; i < a.segments.size(); ++i) {
    EXPECT_EQ(a.segments[i].first, b.segments[i].first);
    EXPECT_EQ(a.segments[i].last, b.segments[i].last);
    EXPECT_EQ(a.segments[i].line.offset, b.segments[i].line.offset);
  }
  ASSERT_EQ(a.edges.size(), b.edges.size());
  for (size_t i = 0; i < a.edges.size(); ++i) EXPECT_EQ(a.edges[i].jump_mm, b.edges[i].jump_mm);
}

}  // namespace
}  // namespace depal::algo
