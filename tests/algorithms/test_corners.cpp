#include <gtest/gtest.h>

#include "depal/algorithms/corners.hpp"
#include "depal/algorithms/layer_scan.hpp"
#include "depal/geometry/pose.hpp"
#include "depal/sim/layer_eval.hpp"
#include "depal/sim/layer_scene.hpp"
#include "depal/sim/lms_scanner.hpp"
#include "support/sim_fixtures.hpp"

namespace depal::algo {
namespace {

// One 300 x 200 x 150 box at the origin (yaw 0); the sensor at mid height, 600 mm from the
// box's (+x, +y) corner along the outward bisector, looking at it: the corner is at (600, 0) in
// the sensor frame with its sides at -45 and +45 deg.
sim::Scene one_box() {
  sim::Scene s;
  s.boxes.push_back(test::scene_box(Vec3(0, 0, 75), Vec3(300, 200, 150)));
  return s;
}

Iso3 sensor_pose() {
  Iso3 T = Iso3::Identity();
  T.linear() = rot_z(deg2rad(-135.0));
  T.translation() = Vec3(150, 100, 75) + 600.0 * Vec3(1, 1, 0).normalized();
  return T;
}

sim::LmsConfig ideal_lms() {
  sim::LmsConfig c;
  c.random_error_mm = 0.0;
  c.resolution_mm = 0.0;
  c.footprint_samples = 1;
  return c;
}

double side_error_deg(const Corner& c, double a_deg, double b_deg) {
  const double s =
      angle_distance(c.side_rad[0], deg2rad(a_deg)) + angle_distance(c.side_rad[1], deg2rad(b_deg));
  const double x =
      angle_distance(c.side_rad[0], deg2rad(b_deg)) + angle_distance(c.side_rad[1], deg2rad(a_deg));
  return rad2deg(0.5 * std::min(s, x));  // mean over the two sides
}

TEST(Corners, NoiseFreeBoxCornerBothMethods) {
  sim::LmsScanner scanner(ideal_lms());
  const PolarScan scan = scanner.scan(one_box(), sensor_pose());
  for (auto method : {SegmentationMethod::kPaper, SegmentationMethod::kRobust}) {
    const auto r = analyse_layer_scan(scan, LayerScanConfig::for_method(method));
    ASSERT_EQ(r.corners.size(), 1u) << static_cast<int>(method);
    const Corner& c = r.corners[0];
    // Paper: the edge midpoint, within a beam spacing (2.6 mm at 600 mm); robust: the
    // intersection of the fitted lines.
    const double tol = method == SegmentationMethod::kPaper ? 3.0 : 0.5;
    EXPECT_NEAR(c.position.x(), 600.0, tol);
    EXPECT_NEAR(c.position.y(), 0.0, tol);
    EXPECT_LT(side_error_deg(c, -45.0, 45.0), 0.2);
    EXPECT_NEAR(rad2deg(c.magnitude_rad), 90.0, 0.3);
    // Sides point away from the corner and are seen (nearly) whole: 300 and 200 mm.
    EXPECT_NEAR(std::max(c.side_length_mm[0], c.side_length_mm[1]), 300.0, 8.0);
    EXPECT_NEAR(std::min(c.side_length_mm[0], c.side_length_mm[1]), 200.0, 8.0);
  }
}

TEST(Corners, RobustUnderLmsNoiseAndMixedPixels) {
  int found = 0;
  for (std::uint64_t seed = 1; seed <= 20; ++seed) {
    sim::LmsConfig cfg = sim::LmsConfig::lms200_paper();
    cfg.seed = seed;
    sim::LmsScanner scanner(cfg);
    const auto r = analyse_layer_scan(scanner.scan(one_box(), sensor_pose()),
                                      LayerScanConfig::for_method(SegmentationMethod::kRobust));
    ASSERT_LE(r.corners.size(), 1u) << seed;  // never a false corner
    if (r.corners.empty()) continue;
    ++found;
    const Corner& c = r.corners[0];
    EXPECT_LT((c.position - Vec2(600, 0)).norm(), 5.0) << seed;
    EXPECT_LT(side_error_deg(c, -45.0, 45.0), 2.0) << seed;
    EXPECT_NEAR(rad2deg(c.magnitude_rad), 90.0, 3.0) << seed;
  }
  EXPECT_EQ(found, 20);
}

TEST(Corners, RobustOnSimulatedLayersMeetsTheIssueBarsAgainstTruth) {
  // 200 simulated LMS200 layer scans (a seed that eval2d's reported seeds 1-3 do not use), every
  // corner stage path (edges, side ends, free space, line test) on real noise: the issue's bars
  // against the simulator's truth corners, with eval2d's matching and classes.
  sim::LayerScanSetConfig set;
  set.seed = 7;
  set.count = 200;
  const auto cfg = LayerScanConfig::for_method(SegmentationMethod::kRobust);
  sim::CornerEvaluator ev;
  ScanLineWorkspace ws;
  LayerScanResult r;
  for (int i = 0; i < set.count; ++i) {
    const auto s = sim::simulate_layer_scan(set, i);
    analyse_layer_scan(s.scan, cfg, ws, r);
    ev.add(s.corners, r.corners);
  }
  const auto e = ev.result();
  ASSERT_GE(e.truth_corners, 100);
  EXPECT_GE(e.recall(), 0.98);
  EXPECT_LE(e.false_rate(), 0.01);
  EXPECT_LE(e.distance_mm.mean, 2.5);
  EXPECT_LE(e.orientation_deg.mean, 0.5);
  EXPECT_LE(e.magnitude_deg.mean, 1.0);
}

// Points sampled every `step` mm along a polyline (no ray casting needed for these checks).
std::vector<Vec2> polyline(const std::vector<Vec2>& v, double step) {
  std::vector<Vec2> out;
  for (size_t i = 0; i + 1 < v.size(); ++i) {
    const double len = (v[i + 1] - v[i]).norm();
    for (double t = 0; t < len; t += step) out.push_back(v[i] + t / len * (v[i + 1] - v[i]));
  }
  out.push_back(v.back());
  return out;
}

ScanLineConfig noise_free(SegmentationMethod m) {
  ScanLineConfig c;
  c.method = m;
  return c;
}

TEST(Corners, ConcaveCornerIsNotABoxCorner) {
  // The inside of an L seen from the origin: the apex is farther than the sides' far ends.
  const auto pts = polyline({Vec2(800, -300), Vec2(1000, 0), Vec2(800, 300)}, 3.0);
  for (auto m : {SegmentationMethod::kPaper, SegmentationMethod::kRobust}) {
    const auto seg = segment_scan_line(pts, noise_free(m));
    ASSERT_EQ(seg.segments.size(), 2u);
    CornerConfig cc;
    cc.method = m;
    EXPECT_TRUE(detect_corners(pts, seg, cc).empty());
    // The same corner mirrored toward the sensor is convex and is found.
    const auto conv = polyline({Vec2(1000, -300), Vec2(800, 0), Vec2(1000, 300)}, 3.0);
    const auto seg2 = segment_scan_line(conv, noise_free(m));
    // The sides of (200, 300) are at 56.3 deg to each other's normal: 2 x 56.3 = 112.6 deg.
    cc.right_angle_tolerance_deg = 25.0;
    cc.square_fit = false;  // not a box corner: no perpendicular joint fit
    const auto corners = detect_corners(conv, seg2, cc);
    ASSERT_EQ(corners.size(), 1u);
    EXPECT_NEAR(rad2deg(corners[0].magnitude_rad), 180.0 - 2.0 * rad2deg(std::atan2(200, 300)),
                0.2);
  }
}

TEST(Corners, AngleAndSideLengthThresholds) {
  // A convex 90 deg corner with sides of 100 and 70 mm.
  const Vec2 apex(700, 0);
  const Vec2 a = apex + 100.0 * Vec2(1, -1).normalized(), b = apex + 70.0 * Vec2(1, 1).normalized();
  const auto pts = polyline({a, apex, b}, 2.0);
  for (auto m : {SegmentationMethod::kPaper, SegmentationMethod::kRobust}) {
    const auto seg = segment_scan_line(pts, noise_free(m));
    CornerConfig cc;
    cc.method = m;
    ASSERT_EQ(detect_corners(pts, seg, cc).size(), 1u);
    cc.min_side_mm = 80.0;  // the 70 mm side is now too short
    EXPECT_TRUE(detect_corners(pts, seg, cc).empty());
  }
  // A 120 deg convex corner is no box corner at the default tolerance.
  const Vec2 c = apex + 150.0 * Vec2(std::cos(deg2rad(60)), std::sin(deg2rad(60)));
  const Vec2 d = apex + 150.0 * Vec2(std::cos(deg2rad(-60)), std::sin(deg2rad(-60)));
  const auto wide = polyline({d, apex, c}, 2.0);
  const auto seg = segment_scan_line(wide, noise_free(SegmentationMethod::kRobust));
  EXPECT_TRUE(detect_corners(wide, seg, CornerConfig{}).empty());
}

// A 300 x 200 x 150 box yawed by 35 deg whose 300 mm side is seen at `incidence_deg` from a
// sensor 700 mm from the corner, looking back at it; the truth corner in the sensor frame.
struct GrazingView {
  sim::Scene scene;
  Iso3 T_world_sensor = Iso3::Identity();
  Vec2 corner_sensor = Vec2::Zero();
};

GrazingView grazing_view(double incidence_deg) {
  GrazingView v;
  v.scene.boxes.push_back(test::scene_box(Vec3(0, 0, 75), Vec3(300, 200, 150)));
  const double yaw = deg2rad(35.0);
  v.scene.boxes[0].box.T_world_box.linear() = rot_z(yaw);
  const Vec3 corner = v.scene.boxes[0].box.T_world_box * Vec3(150, 100, 0);
  const Vec3 side_normal = rot_z(yaw) * Vec3(0, 1, 0);
  const Vec3 to_sensor = rot_z(deg2rad(-incidence_deg)) * side_normal;
  v.T_world_sensor.translation() = corner + 700.0 * to_sensor;
  v.T_world_sensor.linear() = rot_z(std::atan2(-to_sensor.y(), -to_sensor.x()));
  v.corner_sensor = (v.T_world_sensor.inverse() * corner).head<2>();
  return v;
}

/// The robust core on one LMS200 scan of the view (noise drawn from `seed`).
LayerScanResult robust_scan(const GrazingView& v, std::uint64_t seed) {
  sim::LmsConfig cfg = sim::LmsConfig::lms200_paper();
  cfg.seed = seed;
  sim::LmsScanner scanner(cfg);
  return analyse_layer_scan(scanner.scan(v.scene, v.T_world_sensor),
                            LayerScanConfig::for_method(SegmentationMethod::kRobust));
}

TEST(Corners, RobustFindsCornerWithGrazingSide) {
  // The box yawed so that its 300 mm side is seen at ~80 deg incidence by few, widely spaced
  // beams: under LMS200 noise the robust method still finds the corner, accurately (the grazing
  // side's points are precise across it: the range error lies almost along it).
  const GrazingView v = grazing_view(80.0);
  int found = 0;
  for (std::uint64_t seed = 1; seed <= 20; ++seed) {
    const auto r = robust_scan(v, seed);
    ASSERT_LE(r.corners.size(), 1u) << seed;
    if (r.corners.empty()) continue;
    ++found;
    EXPECT_LT((r.corners[0].position - v.corner_sensor).norm(), 5.0) << seed;
    EXPECT_NEAR(rad2deg(r.corners[0].magnitude_rad), 90.0, 3.0) << seed;
  }
  EXPECT_GE(found, 18);
}

TEST(Corners, RobustSideStopsAtTheEndOfItsFace) {
  // A convex corner whose 150 mm side continues, after an 8 mm step back, into a second face
  // parallel to it (the next box of a row): the segmentation keeps both faces in one segment,
  // but with a precise sensor (1 mm range sigma) the local side fit ends at the step, so the
  // corner is exact and the side 150 mm long.
  const Vec2 apex(700, 0);
  const Vec2 u = Vec2(1, -1).normalized(), v = Vec2(1, 1).normalized();
  auto pts = polyline({apex + 200.0 * u, apex, apex + 150.0 * v}, 2.0);
  const auto more = polyline({apex + 155.0 * v + 8.0 * u, apex + 400.0 * v + 8.0 * u}, 2.0);
  pts.insert(pts.end(), more.begin(), more.end());
  const auto seg = segment_scan_line(pts, noise_free(SegmentationMethod::kRobust));
  ASSERT_EQ(seg.segments.size(), 2u);
  CornerConfig cc;
  cc.range_sigma_mm = 1.0;
  const auto corners = detect_corners(pts, seg, cc);
  ASSERT_EQ(corners.size(), 1u);
  EXPECT_LT((corners[0].position - apex).norm(), 0.5);
  EXPECT_NEAR(std::min(corners[0].side_length_mm[0], corners[0].side_length_mm[1]), 150.0, 3.0);
  // At LMS200 noise (5.8 mm) an 8 mm step at 45 deg incidence is within the noise: one side.
  const auto lms = detect_corners(pts, seg, CornerConfig{});
  ASSERT_EQ(lms.size(), 1u);
  EXPECT_GT(std::max(lms[0].side_length_mm[0], lms[0].side_length_mm[1]), 350.0);
}

TEST(Corners, RobustFindsCornerWithSparseGrazingSide) {
  // At 88 deg incidence the 300 mm side is seen by 3-5 beams 50-100 mm apart, mostly too few
  // for a segment of its own: the corner is hypothesised at the end of the 200 mm side and its
  // sparse side read off the beams past it as the perpendicular line. Truth from the simulator;
  // tolerances: 5 mm position, magnitude (free fits) within 5 deg, the sparse side seen over
  // most of its 300 mm. Measured: found in 14 of the 20 noise draws, 9 of them at a side's end
  // (the others have fewer than 3 beams consistent with the side).
  const GrazingView v = grazing_view(88.0);
  int found = 0, at_side_end = 0;
  for (std::uint64_t seed = 1; seed <= 20; ++seed) {
    const auto r = robust_scan(v, seed);
    ASSERT_LE(r.corners.size(), 1u) << seed;
    if (r.corners.empty()) continue;
    ++found;
    const Corner& c = r.corners[0];
    at_side_end += c.left_segment < 0 || c.right_segment < 0 || c.jump_mm == 0.0;
    EXPECT_LT((c.position - v.corner_sensor).norm(), 5.0) << seed;
    EXPECT_NEAR(rad2deg(c.magnitude_rad), 90.0, 5.0) << seed;
    EXPECT_GE(std::min(c.side_length_mm[0], c.side_length_mm[1]), 180.0) << seed;
  }
  EXPECT_GE(found, 12);
  EXPECT_GE(at_side_end, 5);  // the new path is exercised
}

TEST(Corners, RobustRefusesWellMeasuredSidesOffSquare) {
  // Two densely sampled sides (200 and 150 mm, every 2 mm) meeting at 97 deg: inside the
  // paper's 10 deg tolerance, but their fits are far too good for a 7 deg error (each side's
  // direction sigma is about 0.15 deg), so the robust method refuses it as not square; the
  // paper's test keeps it. At 92 deg it lies within 3 sigma of square plus the 1 deg allowance
  // for real cartons and is found. (Seen in the layer2d cell: a 6-point grazing run through
  // two boxes paired with a face at 99.6 deg moved the grasp 24 mm.)
  const Vec2 apex(700, 0);
  const auto corner_at = [&](double angle_deg) {
    const double h = deg2rad(angle_deg / 2.0);
    return polyline({apex + 200.0 * Vec2(std::cos(h), -std::sin(h)), apex,
                     apex + 150.0 * Vec2(std::cos(h), std::sin(h))},
                    2.0);
  };
  const auto off = corner_at(97.0);
  const auto seg = segment_scan_line(off, noise_free(SegmentationMethod::kRobust));
  std::vector<Corner> corners;
  std::vector<RefusedCorner> refused;
  detect_corners(off, seg, CornerConfig{}, corners, &refused);
  EXPECT_TRUE(corners.empty());
  EXPECT_TRUE(std::any_of(refused.begin(), refused.end(), [&](const RefusedCorner& r) {
    return r.reason == CornerRefusal::kNotSquare && (r.position - apex).norm() < 40.0;
  }));
  CornerConfig paper;
  paper.method = SegmentationMethod::kPaper;
  EXPECT_EQ(
      detect_corners(off, segment_scan_line(off, noise_free(SegmentationMethod::kPaper)), paper)
          .size(),
      1u);
  const auto near_square = corner_at(92.0);
  const auto found = detect_corners(
      near_square, segment_scan_line(near_square, noise_free(SegmentationMethod::kRobust)),
      CornerConfig{});
  ASSERT_EQ(found.size(), 1u);
  EXPECT_LT((found[0].position - apex).norm(), 3.0);
}

TEST(Corners, RobustRefusesCornerThatBeamsSeeThrough) {
  // A convex corner (sides 200 and 150 mm) with one beam of the 150 mm side returning from
  // 300 mm behind it, 30 mm from the apex: that beam went through where the box would be, so the
  // side cannot run on past it and the corner is refused (a box side seen over < 60 mm), with
  // the reason. Without that beam the corner is found.
  const Vec2 apex(700, 0);
  const Vec2 u = Vec2(1, -1).normalized(), v = Vec2(1, 1).normalized();
  const auto clean = polyline({apex + 200.0 * u, apex, apex + 150.0 * v}, 2.0);
  const auto seg_clean = segment_scan_line(clean, noise_free(SegmentationMethod::kRobust));
  ASSERT_EQ(detect_corners(clean, seg_clean, CornerConfig{}).size(), 1u);
  auto pts = clean;
  size_t k = 0;
  for (size_t i = 0; i < pts.size(); ++i)
    if (std::abs(v.dot(pts[i] - apex) - 30.0) < std::abs(v.dot(pts[k] - apex) - 30.0)) k = i;
  pts[k] *= 1.0 + 300.0 / pts[k].norm();
  const auto seg = segment_scan_line(pts, noise_free(SegmentationMethod::kRobust));
  std::vector<Corner> corners;
  std::vector<RefusedCorner> refused;
  detect_corners(pts, seg, CornerConfig{}, corners, &refused);
  EXPECT_TRUE(corners.empty());
  const bool see_through = std::any_of(refused.begin(), refused.end(), [&](const RefusedCorner& r) {
    return r.reason == CornerRefusal::kSeeThrough && (r.position - apex).norm() < 40.0;
  });
  EXPECT_TRUE(see_through);
  EXPECT_STREQ(to_string(CornerRefusal::kSeeThrough), "see-through");
}

}  // namespace
}  // namespace depal::algo
