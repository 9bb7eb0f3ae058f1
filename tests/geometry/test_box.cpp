#include "depal/geometry/box.hpp"

#include <gtest/gtest.h>

#include "depal/geometry/pose.hpp"

namespace depal {
namespace {

TEST(OrientedBox, RayHitsTopFaceFromAbove) {
  OrientedBox b;
  b.size_mm = Vec3(300, 200, 100);
  b.T_world_box = make_pose(Vec3(0, 0, 50), Quat(Eigen::AngleAxisd(0.4, Vec3::UnitZ())));
  const auto hit = intersect_ray(b, Vec3(10, 10, 1000), -Vec3::UnitZ());
  ASSERT_TRUE(hit);
  EXPECT_NEAR(hit->distance_mm, 900.0, 1e-9);
  EXPECT_LT((hit->normal_world - Vec3::UnitZ()).norm(), 1e-12);
  EXPECT_EQ(hit->face, 5);
  EXPECT_FALSE(intersect_ray(b, Vec3(1000, 0, 1000), -Vec3::UnitZ()));
  EXPECT_FALSE(intersect_ray(b, Vec3(0, 0, 50), Vec3::UnitZ())) << "a ray from inside never enters";
}

TEST(OrientedBox, ContainsAndCorners) {
  OrientedBox b;
  b.size_mm = Vec3(2, 4, 6);
  EXPECT_TRUE(b.contains(Vec3(0.9, 1.9, 2.9)));
  EXPECT_FALSE(b.contains(Vec3(1.1, 0, 0)));
  EXPECT_FALSE(b.contains(Vec3(0.9, 0, 0), 0.2));
  const auto c = b.corners_world();
  EXPECT_EQ(c[7], Vec3(1, 2, 3));
  EXPECT_EQ(c[0], Vec3(-1, -2, -3));
}

}  // namespace
}  // namespace depal
