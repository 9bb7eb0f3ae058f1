#include <gtest/gtest.h>

#include <random>

#include "depal/geometry/box_overlap.hpp"
#include "depal/geometry/pose.hpp"

namespace depal {
namespace {

OrientedBox make_box(const Vec3& centre, const Vec3& size, const Mat3& R = Mat3::Identity()) {
  OrientedBox b;
  b.size_mm = size;
  b.T_world_box.linear() = R;
  b.T_world_box.translation() = centre;
  return b;
}

TEST(BoxOverlap, AxisAlignedGapIsExactDistance) {
  const OrientedBox a = make_box(Vec3(0, 0, 0), Vec3(400, 300, 200));
  const OrientedBox b = make_box(Vec3(400 + 2.5, 0, 0), Vec3(400, 300, 200));
  EXPECT_NEAR(sat_separation(a, b), 2.5, 1e-9);
  EXPECT_FALSE(boxes_overlap(a, b));
  const OrientedBox c = make_box(Vec3(400 - 3.0, 50, 0), Vec3(400, 300, 200));
  EXPECT_NEAR(sat_separation(a, c), -3.0, 1e-9);
  EXPECT_TRUE(boxes_overlap(a, c));
  EXPECT_FALSE(boxes_overlap(a, c, 3.5));  // within the tolerance
}

TEST(BoxOverlap, TouchingIsNotOverlapping) {
  const OrientedBox a = make_box(Vec3(0, 0, 100), Vec3(400, 300, 200));
  const OrientedBox top = make_box(Vec3(30, -20, 300), Vec3(400, 300, 200));
  EXPECT_NEAR(sat_separation(a, top), 0.0, 1e-9);
  EXPECT_FALSE(boxes_overlap(a, top));
}

TEST(BoxOverlap, EdgeEdgeAxisSeparatesRotatedBoxes) {
  // a: cube turned 45 deg about z (a vertical edge at x = 70.7); b: cube turned 45 deg about y
  // (a horizontal edge along y at x = centre - 70.7). The edges cross 1 mm apart along x; every
  // face axis still shows overlap, only the edge-edge axis z x y separates them.
  const double e = 50.0 * std::sqrt(2.0);
  const Mat3 Ra = Eigen::AngleAxisd(deg2rad(45), Vec3::UnitZ()).toRotationMatrix();
  const Mat3 Rb = Eigen::AngleAxisd(deg2rad(45), Vec3::UnitY()).toRotationMatrix();
  const OrientedBox a = make_box(Vec3(0, 0, 0), Vec3(100, 100, 100), Ra);
  const OrientedBox b = make_box(Vec3(2 * e + 1.0, 0, 0), Vec3(100, 100, 100), Rb);
  EXPECT_NEAR(sat_separation(a, b), 1.0, 1e-9);
  const OrientedBox c = make_box(Vec3(2 * e - 1.0, 0, 0), Vec3(100, 100, 100), Rb);
  EXPECT_NEAR(sat_separation(a, c), -1.0, 1e-9);
  EXPECT_TRUE(boxes_overlap(a, c));
}

TEST(BoxOverlap, AgreesWithPointSamplingOnRandomPairs) {
  // Property: when a sample point of b lies strictly inside a, SAT must report overlap; when
  // SAT reports a positive separation, no point of b is inside a.
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  int overlaps = 0, separated = 0;
  for (int trial = 0; trial < 300; ++trial) {
    const Mat3 R = Quat(u(rng), u(rng), u(rng), u(rng) + 1e-3).normalized().toRotationMatrix();
    const OrientedBox a = make_box(Vec3::Zero(), Vec3(200, 150, 100));
    const OrientedBox b = make_box(Vec3(u(rng), u(rng), u(rng)) * 250.0, Vec3(180, 120, 60), R);
    const double sep = sat_separation(a, b);
    bool inside = false;
    for (int i = 0; i <= 10 && !inside; ++i)
      for (int j = 0; j <= 10 && !inside; ++j)
        for (int k = 0; k <= 10 && !inside; ++k) {
          const Vec3 p_b = (Vec3(i, j, k) / 10.0 - Vec3::Constant(0.5)).cwiseProduct(b.size_mm);
          inside = a.contains(b.T_world_box * p_b, 0.01);
        }
    if (inside) {
      EXPECT_LT(sep, 0.0) << "trial " << trial;
      ++overlaps;
    }
    if (sep > 0.0) {
      EXPECT_FALSE(inside) << "trial " << trial;
      ++separated;
    }
  }
  EXPECT_GT(overlaps, 20);
  EXPECT_GT(separated, 20);
}

}  // namespace
}  // namespace depal
