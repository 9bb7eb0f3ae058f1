#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>

#include "depal/algorithms/detect3d.hpp"
#include "depal/algorithms/face_regions.hpp"
#include "depal/sim/eval3d.hpp"

namespace depal::algo {
namespace {

// A width x height organized cloud whose pixel (row, col) is point_at(row, col).
template <class PointAt>
OrganizedCloud grid_cloud(int width, int height, PointAt point_at) {
  OrganizedCloud c;
  c.width = width;
  c.height = height;
  c.points_mm.resize(static_cast<size_t>(width * height));
  for (int r = 0; r < height; ++r)
    for (int col = 0; col < width; ++col) c.at(r, col) = point_at(r, col);
  return c;
}

// A 4 mm grid cloud (z up) of a 300 x 200 face at z = 120, its long side at `yaw` from x, centred
// at (12, -7), over a floor at z = 0; an empty edge map (the height step splits the regions).
OrganizedCloud face_over_floor(double yaw) {
  const Vec2 centre(12.0, -7.0), u(std::cos(yaw), std::sin(yaw)), v(-u.y(), u.x());
  return grid_cloud(161, 141, [&](int r, int col) {
    const Vec2 p(-320.0 + 4.0 * col, -280.0 + 4.0 * r);
    const Vec2 d = p - centre;
    const bool on = std::abs(d.dot(u)) <= 150.0 && std::abs(d.dot(v)) <= 100.0;
    return Vec3(p.x(), p.y(), on ? 120.0 : 0.0);
  });
}

EdgeMap no_edges(const OrganizedCloud& c) {
  return EdgeMap{c.width, c.height, std::vector<std::uint8_t>(c.points_mm.size(), 0)};
}

TEST(FaceRegions, MeasuresARotatedFaceInItsPlane) {
  for (double yaw_deg : {0.0, 17.0, 62.0, 90.0}) {
    const double yaw = deg2rad(yaw_deg);
    const OrganizedCloud c = face_over_floor(yaw);
    const FaceRegionResult r = find_face_regions(c, no_edges(c), FaceRegionConfig{});
    const FaceRegion* face = nullptr;
    for (const FaceRegion& f : r.regions)
      if (std::abs(f.centre.z() - 120.0) < 1.0) face = &f;
    ASSERT_NE(face, nullptr) << yaw_deg;
    // The extreme grid points lie within one grid step (4 mm, diagonally 5.7 mm) of the sides.
    EXPECT_NEAR(face->size_mm.x(), 300.0, 8.0) << yaw_deg;
    EXPECT_NEAR(face->size_mm.y(), 200.0, 8.0) << yaw_deg;
    EXPECT_LT((face->centre - Vec3(12.0, -7.0, 120.0)).norm(), 4.0) << yaw_deg;
    EXPECT_GT(std::abs(face->u.dot(Vec3(std::cos(yaw), std::sin(yaw), 0.0))),
              std::cos(deg2rad(2.0)))
        << yaw_deg;
    EXPECT_NEAR(face->plane.normal.z(), 1.0, 1e-9);
    EXPECT_NEAR(face->u.cross(face->v).dot(face->plane.normal), 1.0, 1e-9);
    // The seed pixel lies on the face near its centre.
    const Vec3& seed =
        c.at(static_cast<int>(face->seed_pixel.y()), static_cast<int>(face->seed_pixel.x()));
    EXPECT_LT((seed - face->centre).norm(), 4.0) << yaw_deg;
  }
}

TEST(FaceRegions, SteepAndSmallRegionsAreNoFaces) {
  // A wall (steep plane) and a patch below min_pixels give no region; the floor does.
  OrganizedCloud c = grid_cloud(60, 60, [](int r, int col) {
    const double x = 5.0 * col, y = 5.0 * r;
    // Left half: a 60 deg slope (rises 8.7 mm per 5 mm step); right half: level floor.
    return col < 30 ? Vec3(x, y, 500.0 + 1.732 * x) : Vec3(x, y, 0.0);
  });
  c.at(10, 45) = Vec3(225.0, 50.0, 300.0);  // a one-pixel spike: too small to be a face
  FaceRegionConfig cfg;
  cfg.max_step_mm = 10.0;
  const FaceRegionResult r = find_face_regions(c, no_edges(c), cfg);
  ASSERT_EQ(r.regions.size(), 1u);
  EXPECT_NEAR(r.regions[0].centre.z(), 0.0, 1e-9);
  EXPECT_EQ(r.components, 2);  // the slope was a component, but not an upward face
}

TEST(FaceRegions, EdgePixelsBoundRegions) {
  // A level plane cut by a line of edge pixels is two regions.
  const OrganizedCloud c =
      grid_cloud(40, 30, [](int r, int col) { return Vec3(10.0 * col, 10.0 * r, 50.0); });
  EdgeMap e = no_edges(c);
  for (int r = 0; r < 30; ++r) e.flags[static_cast<size_t>(r * 40 + 20)] = kRowJump;
  const FaceRegionResult r = find_face_regions(c, e, FaceRegionConfig{});
  // Columns 0-19 and 21-39: 190 and 180 mm wide, 290 mm long (pixel centres).
  ASSERT_EQ(r.regions.size(), 2u);
  EXPECT_NEAR(r.regions[0].size_mm.x(), 290.0, 1e-6);
  EXPECT_NEAR(r.regions[0].size_mm.y(), 190.0, 1e-6);
  EXPECT_NEAR(r.regions[1].size_mm.x(), 290.0, 1e-6);
  EXPECT_NEAR(r.regions[1].size_mm.y(), 180.0, 1e-6);
}

TEST(FaceRegions, TwoThreadsGiveTheSameRegions) {
  for (auto sensor : {sim::SensorKind::sweep, sim::SensorKind::camera}) {
    const sim::Scenario3d s = sim::simulate_scenario(sim::SceneKind::jumbled, sensor, 5);
    const Detect3dConfig detect = sim::detection_config_for(s);
    const Detect3dResult f = detect_features(s.cloud, detect);
    FaceRegionConfig config = detect.regions;
    config.parallel = true;
    const FaceRegionResult a = find_face_regions(f.cloud_detect, f.edges, config);
    config.parallel = false;
    const FaceRegionResult b = find_face_regions(f.cloud_detect, f.edges, config);
    ASSERT_GE(a.regions.size(), 3u);
    EXPECT_EQ(a.components, b.components);
    ASSERT_EQ(a.regions.size(), b.regions.size());
    for (size_t i = 0; i < a.regions.size(); ++i) {
      const FaceRegion &x = a.regions[i], &y = b.regions[i];
      EXPECT_EQ(x.pixels, y.pixels) << i;
      EXPECT_EQ(x.plane.normal, y.plane.normal) << i;
      EXPECT_EQ(x.plane.offset, y.plane.offset) << i;
      EXPECT_EQ(x.plane.centroid, y.plane.centroid) << i;
      EXPECT_EQ(x.plane.rms, y.plane.rms) << i;
      EXPECT_EQ(x.centre, y.centre) << i;
      EXPECT_EQ(x.u, y.u) << i;
      EXPECT_EQ(x.v, y.v) << i;
      EXPECT_EQ(x.size_mm, y.size_mm) << i;
      EXPECT_EQ(x.seed_pixel, y.seed_pixel) << i;
    }
  }
}

TEST(FaceRegions, BadInput) {
  OrganizedCloud c;
  c.width = 4;
  c.height = 3;
  c.points_mm.assign(12, Vec3::Zero());
  EdgeMap e{4, 2, std::vector<std::uint8_t>(8, 0)};
  EXPECT_THROW(find_face_regions(c, e, FaceRegionConfig{}), std::invalid_argument);
  // All invalid: nothing found, not an error.
  c.points_mm.assign(12, Vec3::Constant(NAN));
  EXPECT_TRUE(find_face_regions(c, no_edges(c), FaceRegionConfig{}).regions.empty());
}

}  // namespace
}  // namespace depal::algo
