#include <gtest/gtest.h>

#include <cmath>

#include "depal/sim/sweep.hpp"
#include "support/sim_fixtures.hpp"

namespace depal::sim {
namespace {

// One 400 x 300 x 180 box in the middle of the pallet.
Scene one_box() {
  Scene s;
  s.pallet.size_mm = Vec2(1500, 700);
  s.boxes.push_back(test::scene_box(Vec3(0, 0, 90), Vec3(400, 300, 180)));
  return s;
}

TEST(Sweep, DefaultGeometry) {
  const SweepSensor sensor(SweepConfig{});
  EXPECT_EQ(sensor.config().line_count(), 151);
  const SweepScan scan = sensor.scan(one_box());
  EXPECT_EQ(scan.cloud.height, 151);
  EXPECT_EQ(scan.cloud.width, 401);
  ASSERT_EQ(scan.T_world_sensor.size(), 151u);
  ASSERT_EQ(scan.cloud.points_mm.size(), 151u * 401u);
  // Scan lines 10 mm apart, 1.5 m above the pallet; every point of a row lies in its scan plane.
  for (int r = 0; r < 151; ++r) {
    const Vec3 o = scan.T_world_sensor[static_cast<size_t>(r)].translation();
    EXPECT_NEAR(o.x(), -750.0 + 10.0 * r, 1e-9);
    EXPECT_NEAR(o.z(), 1500.0, 1e-9);
    for (int c = 0; c < 401; ++c) {
      const Vec3& p = scan.cloud.at(r, c);
      if (OrganizedCloud::valid(p)) {
        EXPECT_NEAR(p.x(), o.x(), 1e-6);
      }
    }
  }
  // The central beam looks straight down, column 0 toward -y.
  const Iso3& T = scan.T_world_sensor[75];
  EXPECT_NEAR((T.linear() * Vec3::UnitX() - Vec3(0, 0, -1)).norm(), 0.0, 1e-12);
  EXPECT_LT(scan.cloud.at(75, 0).y(), scan.cloud.at(75, 400).y());
}

TEST(Sweep, DeterministicForSameSeed) {
  const SweepSensor sensor(SweepConfig{});
  const Scene s = one_box();
  const SweepScan a = sensor.scan(s), b = sensor.scan(s);
  test::expect_identical_clouds(a.cloud, b.cloud);
  SweepConfig other;
  other.lms.seed = 99;
  const SweepScan c = SweepSensor(other).scan(s);
  const int differ = test::differing_pixels(a.cloud, c.cloud);
  EXPECT_GT(differ, 1000);
}

TEST(Sweep, BoxTopAtKnownHeightWithinNoise) {
  SweepConfig ideal_cfg;
  ideal_cfg.ideal = true;
  const Scene s = one_box();
  const SweepScan ideal = SweepSensor(ideal_cfg).scan(s);
  const SweepScan noisy = SweepSensor(SweepConfig{}).scan(s);
  int n = 0;
  double sum = 0.0, sum2 = 0.0;
  for (int r = 0; r < 151; ++r)
    for (int c = 0; c < 401; ++c) {
      const Vec3& p = ideal.cloud.at(r, c);
      ASSERT_TRUE(OrganizedCloud::valid(p));
      const bool on_top = std::abs(p.x()) < 190 && std::abs(p.y()) < 140;
      const std::uint32_t label = ideal.cloud.label[static_cast<size_t>(r * 401 + c)];
      const bool far = std::abs(p.x()) > 210 || std::abs(p.y()) > 160;
      if (on_top) {
        EXPECT_EQ(label, 1u);
      }
      if (far) {
        EXPECT_EQ(label, 0u);
      }
      if (on_top) {
        EXPECT_NEAR(p.z(), 180.0, 1e-6);
        const Vec3& q = noisy.cloud.at(r, c);
        ASSERT_TRUE(OrganizedCloud::valid(q));
        EXPECT_NEAR(q.z(), 180.0, 5 * 5.0 + 1.0);
        sum += q.z() - 180.0;
        sum2 += (q.z() - 180.0) * (q.z() - 180.0);
        ++n;
      } else if (far && std::abs(p.x()) < 740 && std::abs(p.y()) < 340) {
        EXPECT_NEAR(p.z(), 0.0, 1e-6);  // the pallet
      }
    }
  ASSERT_GT(n, 1000);
  const double mean = sum / n, sigma = std::sqrt(sum2 / n - mean * mean);
  EXPECT_NEAR(mean, 0.0, 0.6);   // unbiased
  EXPECT_NEAR(sigma, 5.0, 0.8);  // the configured random error (plus 1 mm quantisation)
}

TEST(Sweep, MixedPixelsAtBoxEdges) {
  // Without noise, every return off the surfaces is a mixed pixel: a
  // footprint straddling the box edge returns a range between the two surfaces.
  SweepConfig cfg;
  cfg.lms.random_error_mm = 0.0;
  cfg.lms.resolution_mm = 0.0;
  cfg.lms.beam_divergence_deg = 1.0;
  const SweepScan scan = SweepSensor(cfg).scan(one_box());
  int mixed = 0;
  for (const Vec3& p : scan.cloud.points_mm) {
    if (!OrganizedCloud::valid(p)) continue;
    // Between the pallet top and the box top (below 0 are the pallet's own edge pixels); only
    // across the box edges at y = +-150 (the edges at x = +-200 lie in scan planes).
    if (p.z() < 0.5 || std::abs(p.z() - 180.0) < 0.5) continue;
    EXPECT_GT(std::abs(p.y()), 140.0);
    EXPECT_LT(std::abs(p.y()), 260.0);
    ++mixed;
  }
  EXPECT_GT(mixed, 20);
}

TEST(Sweep, AlongGivenPoses) {
  SweepConfig cfg;
  cfg.ideal = true;
  const SweepSensor sensor(cfg);
  const Scene s = one_box();
  // The configured poses reproduce scan(); other poses (lower, turned 90 deg) also see the top.
  std::vector<Iso3> poses;
  for (int r = 0; r < 151; ++r) poses.push_back(sensor.sensor_pose(r));
  test::expect_identical_clouds(sensor.scan(s, poses).cloud, sensor.scan(s).cloud);
  poses.clear();
  for (int r = 0; r < 5; ++r) {
    Iso3 T = sensor.sensor_pose(0);
    T.linear() = Eigen::AngleAxisd(kPi / 2, Vec3::UnitZ()).toRotationMatrix() * T.linear();
    T.translation() = Vec3(0.0, -20.0 + 10.0 * r, 1000.0);
    poses.push_back(T);
  }
  const SweepScan scan = sensor.scan(s, poses);
  ASSERT_EQ(scan.cloud.height, 5);
  for (int r = 0; r < 5; ++r) {
    EXPECT_NEAR(scan.cloud.at(r, 200).z(), 180.0, 1e-6);
    EXPECT_NEAR(scan.cloud.at(r, 200).y(), -20.0 + 10.0 * r, 1e-6);
  }
}

TEST(Sweep, ViewpointInsideTheSweptVolumeOnly) {
  const SweepSensor sensor(SweepConfig{});
  const auto v = sensor.viewpoint(Vec3(103.0, 20.0, 180.0));
  ASSERT_TRUE(v.has_value());
  EXPECT_NEAR(v->x(), 100.0, 1e-9);
  EXPECT_NEAR(v->z(), 1500.0, 1e-9);
  EXPECT_FALSE(sensor.viewpoint(Vec3(800.0, 0.0, 0.0)).has_value());   // beyond the last line
  EXPECT_FALSE(sensor.viewpoint(Vec3(0.0, 3000.0, 0.0)).has_value());  // outside the 100 deg fan
}

TEST(Sweep, RejectsBadConfig) {
  SweepConfig c;
  c.line_spacing_mm = 0.0;
  EXPECT_THROW(SweepSensor{c}, std::invalid_argument);
  c = SweepConfig{};
  c.direction_world = Vec3::UnitZ();
  EXPECT_THROW(SweepSensor{c}, std::invalid_argument);
  c = SweepConfig{};
  c.lms.beam_count = 1;
  EXPECT_THROW(SweepSensor{c}, std::invalid_argument);
}

}  // namespace
}  // namespace depal::sim
