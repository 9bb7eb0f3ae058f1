#include <gtest/gtest.h>

#include "depal/interfaces/error.hpp"
#include "depal/interfaces/up_option.hpp"

namespace depal::io {
namespace {

TEST(UpOption, Parses) {
  EXPECT_TRUE(parse_up_option("auto").automatic);
  const UpOption o = parse_up_option("0,-2, 0");
  EXPECT_FALSE(o.automatic);
  EXPECT_EQ(o.up, Vec3(0, -1, 0));
  EXPECT_LT((parse_up_option("1,1,1").up - Vec3::Ones().normalized()).norm(), 1e-15);
  for (const char* bad : {"", "Auto", "1,2", "1,2,3,4", "0,0,0", "1,x,2", "nan,0,1", "inf,0,0"}) {
    EXPECT_THROW(parse_up_option(bad), std::invalid_argument) << bad;
  }
  try {
    parse_up_option("1,2");
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "--up: expected 'auto' or X,Y,Z (a non-zero direction), got '1,2'");
  }
}

TEST(UpOption, ResolvesGivenAndEstimated) {
  // A horizontal plane 1 m below the sensor (at the origin), seen in a frame with y up.
  OrganizedCloud c;
  c.width = 60;
  c.height = 40;
  for (int r = 0; r < c.height; ++r)
    for (int k = 0; k < c.width; ++k)
      c.points_mm.emplace_back(20.0 * k - 600, -1000, 20.0 * r + 500);
  const UpFrame given = resolve_up(c, parse_up_option("0,0,5"), "c.pcd");
  EXPECT_FALSE(given.estimate);
  EXPECT_TRUE(given.R_zup_cloud.isIdentity(1e-12));
  const UpFrame est = resolve_up(c, parse_up_option("auto"), "c.pcd");
  ASSERT_TRUE(est.estimate);
  EXPECT_EQ(est.estimate->inliers, c.width * c.height);
  EXPECT_LT((est.up - Vec3::UnitY()).norm(), 1e-9);
  EXPECT_LT((est.R_zup_cloud * Vec3::UnitY() - Vec3::UnitZ()).norm(), 1e-9);
  c.points_mm.resize(2);
  c.width = 2;
  c.height = 1;
  try {
    resolve_up(c, parse_up_option("auto"), "c.pcd");
    ADD_FAILURE() << "no error";
  } catch (const InputError& e) {
    EXPECT_STREQ(
        e.what(),
        "c.pcd: --up auto: no support plane found (fewer than 3 valid points); give --up X,Y,Z");
  }
}

}  // namespace
}  // namespace depal::io
