#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <stdexcept>

#include "depal/algorithms/range_filter.hpp"

namespace depal::algo {
namespace {

// A 20 x 20 step: left half at z = 300, right half at z = 0, 5 mm pixels.
OrganizedCloud step_cloud() {
  OrganizedCloud c;
  c.width = c.height = 20;
  c.points_mm.resize(400);
  for (int r = 0; r < 20; ++r)
    for (int col = 0; col < 20; ++col)
      c.at(r, col) = Vec3(col * 5.0, r * 5.0, col < 10 ? 300.0 : 0.0);
  return c;
}

TEST(RangeFilter, RemovesMixedPixelsAndUpwardSpikesKeepsDipsAndSurfaces) {
  OrganizedCloud c = step_cloud();
  c.at(5, 10).z() = 150.0;  // mixed: between the two levels
  c.at(12, 4).z() = 450.0;  // spike above its neighbours
  c.at(15, 4).z() = 150.0;  // one-pixel dip (a narrow gap): kept
  const auto r = filter_range_image(c, RangeFilterConfig{});
  EXPECT_FALSE(OrganizedCloud::valid(r.cloud.at(5, 10)));
  EXPECT_FALSE(OrganizedCloud::valid(r.cloud.at(12, 4)));
  EXPECT_TRUE(OrganizedCloud::valid(r.cloud.at(15, 4)));
  EXPECT_EQ(r.mixed_removed, 1);
  EXPECT_EQ(r.spikes_removed, 1);
  EXPECT_EQ(r.valid_in, 400);
  EXPECT_EQ(r.valid_out, 398);
  // Both sides of the step survive.
  EXPECT_TRUE(OrganizedCloud::valid(r.cloud.at(5, 9)));
  EXPECT_TRUE(OrganizedCloud::valid(r.cloud.at(5, 11)));
}

TEST(RangeFilter, KeepsSteepEvenlySampledSurfaces) {
  OrganizedCloud c = step_cloud();
  for (int r = 0; r < 20; ++r)
    for (int col = 0; col < 20; ++col) c.at(r, col).z() = 40.0 * col;  // 40 mm per pixel: steep
  const auto out = filter_range_image(c, RangeFilterConfig{});
  EXPECT_EQ(out.mixed_removed, 0);
  EXPECT_EQ(out.valid_out, 400);
}

TEST(RangeFilter, RemovesIsolatedPixels) {
  OrganizedCloud c = step_cloud();
  const Vec3 nan = Vec3::Constant(NAN);
  for (auto& p : c.points_mm) p = nan;
  c.at(3, 3) = Vec3(0, 0, 0);
  const auto r = filter_range_image(c, RangeFilterConfig{});
  EXPECT_EQ(r.isolated_removed, 1);
  EXPECT_EQ(r.valid_out, 0);
}

// The lower half of the rows is tested on a second thread: the same pixels go, also at the
// rows where the halves meet (their tests read the other half's pixels).
TEST(RangeFilter, ParallelHalvesRemoveTheSamePixelsAsOneThread) {
  OrganizedCloud c;
  c.width = 37;
  c.height = 24;
  c.points_mm.resize(static_cast<size_t>(c.width * c.height));
  std::uint32_t state = 12345;  // fixed LCG: random steps, spikes, holes and mixed pixels
  const auto next = [&] { return (state = state * 1664525u + 1013904223u) >> 8; };
  for (int r = 0; r < c.height; ++r)
    for (int col = 0; col < c.width; ++col) {
      const std::uint32_t u = next() % 16;
      double z = ((col / 5 + r / 4) % 2) * 200.0;
      if (u == 0) z += 400.0;  // spike
      if (u == 1) z = 100.0;   // between the levels
      c.at(r, col) = u == 2 ? Vec3::Constant(NAN) : Vec3(col * 5.0, r * 5.0, z);
    }
  RangeFilterConfig serial;
  serial.parallel = false;
  const auto one = filter_range_image(c, serial);
  const auto two = filter_range_image(c, RangeFilterConfig{});
  EXPECT_GT(one.mixed_removed, 0);
  EXPECT_GT(one.spikes_removed, 0);
  EXPECT_EQ(two.valid_in, one.valid_in);
  EXPECT_EQ(two.valid_out, one.valid_out);
  EXPECT_EQ(two.mixed_removed, one.mixed_removed);
  EXPECT_EQ(two.spikes_removed, one.spikes_removed);
  EXPECT_EQ(two.isolated_removed, one.isolated_removed);
  for (size_t i = 0; i < c.points_mm.size(); ++i)
    EXPECT_EQ(OrganizedCloud::valid(two.cloud.points_mm[i]),
              OrganizedCloud::valid(one.cloud.points_mm[i]))
        << "pixel " << i;
}

TEST(RangeFilter, BadInput) {
  OrganizedCloud c = step_cloud();
  c.points_mm.pop_back();
  EXPECT_THROW(filter_range_image(c, RangeFilterConfig{}), std::invalid_argument);
  RangeFilterConfig bad;
  bad.jump_mm = 0.0;
  EXPECT_THROW(filter_range_image(step_cloud(), bad), std::invalid_argument);
}

}  // namespace
}  // namespace depal::algo
