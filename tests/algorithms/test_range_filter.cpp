#include <gtest/gtest.h>

#include <stdexcept>

#include "depal/algorithms/range_filter.hpp"
#include "depal/sim/eval3d.hpp"
#include "support/sim_fixtures.hpp"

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

void expect_same_results(const RangeFilterResult& a, const RangeFilterResult& b) {
  test::expect_identical_clouds(a.cloud, b.cloud);
  EXPECT_EQ(a.valid_in, b.valid_in);
  EXPECT_EQ(a.valid_out, b.valid_out);
  EXPECT_EQ(a.mixed_removed, b.mixed_removed);
  EXPECT_EQ(a.spikes_removed, b.spikes_removed);
  EXPECT_EQ(a.isolated_removed, b.isolated_removed);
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

TEST(RangeFilter, TwoThreadsGiveTheSameResult) {
  for (auto sensor : {sim::SensorKind::sweep, sim::SensorKind::camera}) {
    const sim::Scenario3d s = sim::simulate_scenario(sim::SceneKind::jumbled, sensor, 5);
    RangeFilterConfig config = sim::detection_config_for(s).filter;
    config.parallel = true;
    const RangeFilterResult a = filter_range_image(s.cloud, config);
    config.parallel = false;
    const RangeFilterResult b = filter_range_image(s.cloud, config);
    EXPECT_GT(a.mixed_removed + a.spikes_removed, 0);
    expect_same_results(a, b);
  }
}

TEST(RangeFilter, CopyAndInPlaceGiveTheSameResult) {
  // filter_range_image(const&) writes a filtered copy as it decides; (&&) filters in place and
  // applies the removals afterwards. Both must decide on the unfiltered input alike.
  for (auto sensor : {sim::SensorKind::sweep, sim::SensorKind::camera}) {
    const sim::Scenario3d s = sim::simulate_scenario(sim::SceneKind::jumbled, sensor, 5);
    const RangeFilterConfig config = sim::detection_config_for(s).filter;
    const RangeFilterResult a = filter_range_image(s.cloud, config);
    const RangeFilterResult b = filter_range_image(OrganizedCloud(s.cloud), config);
    EXPECT_GT(a.mixed_removed + a.spikes_removed, 0);
    EXPECT_FALSE(a.cloud.label.empty());
    expect_same_results(a, b);
    // Removed pixels are NaN, the others the input's points.
    int removed = 0;
    for (size_t i = 0; i < s.cloud.points_mm.size(); ++i) {
      if (!OrganizedCloud::valid(s.cloud.points_mm[i])) continue;
      if (OrganizedCloud::valid(a.cloud.points_mm[i]))
        EXPECT_EQ(a.cloud.points_mm[i], s.cloud.points_mm[i]) << i;
      else
        ++removed;
    }
    EXPECT_EQ(removed, a.mixed_removed + a.spikes_removed + a.isolated_removed);
  }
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
