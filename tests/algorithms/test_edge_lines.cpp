#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "depal/algorithms/detect3d.hpp"
#include "depal/algorithms/edge_lines.hpp"

namespace depal::algo {
namespace {

// A box corner 700 mm below a camera at the origin (looking down -z), as edge pixels of a
// 100 x 100 image, 1.5 mm of edge per pixel: a long edge A along +x (row 50, columns 10..89)
// and, from its end at column 10, two short edges that the image shows as one column: B up the
// image along +y (a top face's side seen end-on, rows 49..14) and C down the image along -z
// (the front face's vertical edge, rows 51..86). B and C are 54 mm long.
struct Corner {
  OrganizedCloud cloud;
  EdgeMap edges;
};

Corner corner_pixels() {
  Corner k;
  k.cloud.width = k.cloud.height = 100;
  k.cloud.points_mm.assign(100 * 100, Vec3::Constant(NAN));
  k.edges.width = k.edges.height = 100;
  k.edges.flags.assign(100 * 100, 0);
  const auto put = [&](int row, int col, const Vec3& p) {
    k.cloud.points_mm[static_cast<size_t>(row * 100 + col)] = p;
    k.edges.flags[static_cast<size_t>(row * 100 + col)] = kRowJump;
  };
  const Vec3 c(0, 0, -700);
  for (int i = 0; i < 80; ++i) put(50, 10 + i, c + Vec3(1.5 * i, 0, 0));
  for (int j = 1; j <= 36; ++j) put(50 - j, 10, c + Vec3(0, 1.5 * j, 0));
  for (int j = 1; j <= 36; ++j) put(50 + j, 10, c + Vec3(0, 0, -1.5 * j));
  return k;
}

// The camera preset's line settings with the noise that detect_features fills in.
EdgeLineConfig camera_lines() {
  const Detect3dConfig d = Detect3dConfig::camera();
  EdgeLineConfig c = d.lines;
  c.noise_mm = d.edges.scan.resolution_mm + d.edges.scan.random_error_mm;
  c.noise_per_m2 = d.edges.noise.resolution_per_m2 + d.edges.noise.random_error_per_m2;
  c.rays = SensorRays::central(Vec3::Zero());
  return c;
}

// The line along `dir` (unit), nullptr if none.
const EdgeLine* line_along(const EdgeLineResult& r, const Vec3& dir) {
  for (const EdgeLine& l : r.lines)
    if (std::abs(l.line.direction.dot(dir)) > std::cos(deg2rad(5.0))) return &l;
  return nullptr;
}

// Distance from the corner to the nearer end of a line.
double end_gap(const EdgeLine& l) {
  const Vec3 c(0, 0, -700);
  return std::min((l.start - c).norm(), (l.end - c).norm());
}

TEST(EdgeLines, EachEdgeOfACameraCornerReachesTheCorner) {
  // 700 mm away the camera's noise (R + E) is 2.8 mm: A's inliers lie within 3 x 2.8 mm, so it
  // takes 5-6 pixels of each short edge (its least-squares line leans a little toward them),
  // not the 10 that robust.inlier_mm (15 mm) reaches, and B and C, fitted as the two pieces A's
  // removal leaves, end within 8 px (12 mm) of the corner.
  const Corner k = corner_pixels();
  const EdgeLineConfig config = camera_lines();
  ASSERT_GT(config.inlier_errors, 0.0);
  ASSERT_TRUE(config.split_pieces);
  const EdgeLineResult r = extract_edge_lines(k.cloud, k.edges, config);
  ASSERT_EQ(r.lines.size(), 3u);
  const EdgeLine* a = line_along(r, Vec3::UnitX());
  const EdgeLine* b = line_along(r, Vec3::UnitY());
  const EdgeLine* c = line_along(r, Vec3::UnitZ());
  ASSERT_TRUE(a && b && c);
  EXPECT_LE(a->support, 80 + 2 * 6);
  EXPECT_LT(end_gap(*b), 12.0);
  EXPECT_LT(end_gap(*c), 12.0);
  EXPECT_GE(b->support, 30);
  EXPECT_GE(c->support, 30);

  // With the fixed 15 mm (a line scanner's setting) A takes 10 pixels of each: B and C (when
  // they still make lines) start 15 mm or more from the corner.
  EdgeLineConfig fixed = config;
  fixed.inlier_errors = 0.0;
  const EdgeLineResult f = extract_edge_lines(k.cloud, k.edges, fixed);
  const EdgeLine* fa = line_along(f, Vec3::UnitX());
  ASSERT_NE(fa, nullptr);
  EXPECT_GE(fa->support, 80 + 2 * 10);
  for (const Vec3& dir : {Vec3(Vec3::UnitY()), Vec3(Vec3::UnitZ())}) {
    if (const EdgeLine* l = line_along(f, dir)) {
      EXPECT_GT(end_gap(*l), 14.0);
    }
  }
}

TEST(EdgeLines, PiecesLeftByALineAreFittedOneByOne) {
  // With split_pieces the pieces are fitted separately: every pixel of B and C that A did not
  // take ends in B's or C's line. The lines and the pixels they hold are the same whichever
  // order the component's pixels come in (the image flipped left to right).
  const Corner k = corner_pixels();
  const EdgeLineResult r = extract_edge_lines(k.cloud, k.edges, camera_lines());
  ASSERT_EQ(r.lines.size(), 3u);
  int support = 0;
  for (const EdgeLine& l : r.lines) support += l.support;
  EXPECT_EQ(support, 80 + 2 * 36);  // every edge pixel
  EXPECT_EQ(r.unused_pixels, 0);
  Corner m = k;
  for (int row = 0; row < 100; ++row)
    for (int col = 0; col < 100; ++col) {
      const auto i = static_cast<size_t>(row * 100 + col),
                 j = static_cast<size_t>(row * 100 + 99 - col);
      m.cloud.points_mm[j] = k.cloud.points_mm[i];
      m.edges.flags[j] = k.edges.flags[i];
    }
  const EdgeLineResult mr = extract_edge_lines(m.cloud, m.edges, camera_lines());
  ASSERT_EQ(mr.lines.size(), 3u);
  for (const Vec3& dir : {Vec3(Vec3::UnitX()), Vec3(Vec3::UnitY()), Vec3(Vec3::UnitZ())}) {
    const EdgeLine* l = line_along(r, dir);
    const EdgeLine* ml = line_along(mr, dir);
    ASSERT_TRUE(l && ml);
    EXPECT_EQ(l->support, ml->support);
    EXPECT_NEAR(end_gap(*l), end_gap(*ml), 1e-6);
  }
}

TEST(EdgeLines, BadInput) {
  Corner k = corner_pixels();
  k.edges.flags.pop_back();
  EXPECT_THROW(extract_edge_lines(k.cloud, k.edges, camera_lines()), std::invalid_argument);
}

}  // namespace
}  // namespace depal::algo
