#include <gtest/gtest.h>

#include "depal/algorithms/sensor_rays.hpp"

namespace depal::algo {
namespace {

// A 64 x 48 pinhole camera (f = 50 px, centre at the origin, looking down -z) seeing the plane
// z = -1000: pixel (x, y) holds the point of its ray on the plane.
OrganizedCloud plane_image() {
  OrganizedCloud c;
  c.width = 64;
  c.height = 48;
  for (int y = 0; y < c.height; ++y)
    for (int x = 0; x < c.width; ++x)
      c.points_mm.emplace_back((x - 31.5) / 50.0 * 1000.0, (y - 23.5) / 50.0 * 1000.0, -1000.0);
  return c;
}

TEST(SensorRays, PixelNearestRayIsTheProjectionOfThePoint) {
  OrganizedCloud c = plane_image();
  const SensorRays rays = SensorRays::central(Vec3::Zero());
  // A point 400 mm in front of the plane on the ray of pixel (40, 10): found from a guess 6 px off.
  const Vec3 p = 0.6 * c.at(10, 40);
  auto px = pixel_nearest_ray(c, rays, p, Vec2(34, 14), 8);
  ASSERT_TRUE(px);
  EXPECT_EQ(*px, Vec2(40, 10));
  // Outside the window: the nearest pixel of the window (its corner toward the point).
  px = pixel_nearest_ray(c, rays, p, Vec2(30, 20), 4);
  ASSERT_TRUE(px);
  EXPECT_EQ(*px, Vec2(34, 16));
  // A missing pixel: a neighbour of it.
  c.at(10, 40) = Vec3::Constant(std::numeric_limits<double>::quiet_NaN());
  px = pixel_nearest_ray(c, rays, p, Vec2(40, 10), 3);
  ASSERT_TRUE(px);
  EXPECT_NEAR((*px - Vec2(40, 10)).norm(), 1.0, 1e-12);
  // Parallel rays: the pixel straight below the point.
  px = pixel_nearest_ray(c, SensorRays::parallel(-Vec3::UnitZ()), Vec3(0.0, 0.0, 0.0), Vec2(28, 20),
                         10);
  ASSERT_TRUE(px);
  EXPECT_LE(std::abs(px->x() - 31.5), 0.5);
  EXPECT_LE(std::abs(px->y() - 23.5), 0.5);
}

// A surface 600 mm away in columns 0..29 in front of the plane 1000 mm away: a corner of the near
// surface extrapolated one pixel past its edge lies on the ray of a far pixel (31, 20).
TEST(SensorRays, PixelNearestRaySkipsPixelsThatSeePastThePoint) {
  OrganizedCloud c = plane_image();
  for (int y = 0; y < c.height; ++y)
    for (int x = 0; x < 30; ++x) c.at(y, x) *= 0.6;
  const SensorRays rays = SensorRays::central(Vec3::Zero());
  const Vec3 p = 0.6 * c.at(20, 31);
  EXPECT_EQ(pixel_nearest_ray(c, rays, p, Vec2(31, 20), 10), Vec2(31, 20));
  // Pixels seeing more than 50 mm past p are skipped: the near surface's edge pixel.
  EXPECT_EQ(pixel_nearest_ray(c, rays, p, Vec2(31, 20), 10, 50.0), Vec2(29, 20));
  EXPECT_EQ(pixel_nearest_ray(c, rays, p, Vec2(36, 20), 10, 50.0), Vec2(29, 20));
  // A point on the far plane is seen there.
  EXPECT_EQ(pixel_nearest_ray(c, rays, c.at(20, 31), Vec2(31, 20), 10, 50.0), Vec2(31, 20));
  // Every pixel of the window sees past p: the nearest of them.
  EXPECT_EQ(pixel_nearest_ray(c, rays, p, Vec2(40, 20), 5, 50.0), Vec2(35, 20));
}

TEST(SensorRays, PixelNearestRayWithoutValidPixels) {
  OrganizedCloud c = plane_image();
  for (Vec3& p : c.points_mm) p = Vec3::Constant(std::numeric_limits<double>::quiet_NaN());
  const SensorRays rays = SensorRays::central(Vec3::Zero());
  EXPECT_FALSE(pixel_nearest_ray(c, rays, Vec3(0, 0, -500), Vec2(30, 20), 5));
  EXPECT_FALSE(pixel_nearest_ray(plane_image(), rays, Vec3(0, 0, -500), Vec2(NAN, 20), 5));
}

}  // namespace
}  // namespace depal::algo
