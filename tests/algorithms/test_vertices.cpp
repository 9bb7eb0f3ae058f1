#include <gtest/gtest.h>

#include <vector>

#include "depal/algorithms/vertices.hpp"

namespace depal::algo {
namespace {

// A 3D edge line from a to b (image fields unused by these tests beyond being finite).
EdgeLine segment(const Vec3& a, const Vec3& b) {
  EdgeLine l;
  l.line.point = a;
  l.line.direction = (b - a).normalized();
  l.start = a;
  l.end = b;
  l.image_line.point = Vec2(a.x(), a.y());
  l.image_line.direction = Vec2(b.x() - a.x(), b.y() - a.y()).normalized();
  l.image_line.normal = Vec2(-l.image_line.direction.y(), l.image_line.direction.x());
  l.image_line.offset = l.image_line.normal.dot(l.image_line.point);
  l.image_start = Vec2(a.x(), a.y());
  l.image_end = Vec2(b.x(), b.y());
  l.support = 50;
  return l;
}

// An L corner `depth_mm` below a camera at the origin (looking down -z): the first arm along +x,
// the second along +y passing `offset_mm` above the first (the lines' closest-point distance).
std::vector<EdgeLine> corner(double depth_mm, double offset_mm) {
  const Vec3 c(0, 0, -depth_mm);
  return {segment(c, c + Vec3(200, 0, 0)),
          segment(c + Vec3(0, 0, offset_mm), c + Vec3(0, 200, offset_mm))};
}

TEST(Vertices, LCornerAtTheMidpointOfTheClosestPoints) {
  const auto lines = corner(800.0, 4.0);
  const VertexResult r = detect_vertices(lines, VertexConfig{});
  ASSERT_EQ(r.vertices.size(), 1u);
  EXPECT_LT((r.vertices[0].position - Vec3(0, 0, -798)).norm(), 1e-9);
  EXPECT_NEAR(r.vertices[0].line_distance_mm, 4.0, 1e-9);
  EXPECT_NEAR(r.vertices[0].angle_deg, 90.0, 1e-9);
}

// Camera noise: 3 (R + E) at the corner's range bounds the lines' distance (camera preset:
// R + E = 0.5 mm + 4.625 mm/m^2 r^2, i.e. 3.46 mm at 0.8 m -> 10.4 mm allowed; 19 mm at 2 m ->
// the fixed 20 mm bound).
TEST(Vertices, CameraNoiseBoundsTheLineDistanceByRange) {
  VertexConfig c;
  c.line_distance_errors = 3.0;
  c.noise_mm = 0.5;
  c.noise_per_m2 = 4.625;
  c.rays = SensorRays::central(Vec3::Zero());
  EXPECT_EQ(detect_vertices(corner(800.0, 9.0), c).vertices.size(), 1u);
  EXPECT_EQ(detect_vertices(corner(800.0, 12.0), c).vertices.size(), 0u);
  EXPECT_EQ(detect_vertices(corner(2000.0, 18.0), c).vertices.size(), 1u);
  EXPECT_EQ(detect_vertices(corner(2000.0, 21.0), c).vertices.size(), 0u);  // fixed bound
  // Off (line scanners): only the fixed bound.
  c.line_distance_errors = 0.0;
  EXPECT_EQ(detect_vertices(corner(800.0, 12.0), c).vertices.size(), 1u);
}

}  // namespace
}  // namespace depal::algo
