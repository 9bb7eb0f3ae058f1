#include <gtest/gtest.h>

#include "depal/algorithms/calibration.hpp"
#include "depal/geometry/pose.hpp"
#include "depal/sim/calibration_rig.hpp"

namespace depal::sim {
namespace {

// The paper's rig: sensor on the gripper, tool held 300 mm off a pallet corner.
Iso3 scan_tool_pose() {
  Iso3 T = make_pose(Vec3(-850.0, -600.0, 450.0), Quat(Eigen::AngleAxisd(kPi, Vec3::UnitX())));
  T.linear() = T.linear() * rot_z(deg2rad(-45.0));
  return T;
}

Iso3 true_tool_sensor() {
  return make_pose(Vec3(0.0, 180.0, -40.0),
                   Quat(Eigen::AngleAxisd(kPi, Vec3::UnitX())) *
                       Quat(Eigen::AngleAxisd(deg2rad(2.0), Vec3(0.3, 1, 0).normalized())));
}

TEST(CalibrationRig, NoiseFreePairsAreExact) {
  const auto stations = paper_calibration_stations({1100, 600}, 150, 150, scan_tool_pose());
  ASSERT_EQ(stations.size(), 5u);
  std::mt19937_64 rng(1);
  const auto pairs = simulate_calibration(stations, true_tool_sensor(), {0.0, 0.0}, rng);
  for (size_t i = 0; i < stations.size(); ++i)
    EXPECT_LT((true_tool_sensor() * pairs.p_sensor[i] - pairs.p_tool[i]).norm(), 1e-9);
}

struct Errors {
  double rotation_deg, translation_mm;
};

Errors mean_errors(const std::vector<CalibrationStation>& stations, const CalibrationRigConfig& c) {
  std::mt19937_64 rng(2024);
  double rot_sum = 0.0, trans_sum = 0.0;
  const int trials = 1000;
  for (int k = 0; k < trials; ++k) {
    const auto pairs = simulate_calibration(stations, true_tool_sensor(), c, rng);
    const auto r = algo::calibrate_sensor_to_tool(pairs.p_sensor, pairs.p_tool);
    EXPECT_TRUE(r.ok) << r.reason;
    rot_sum += rotation_angle_between(r.T_tool_sensor.linear(), true_tool_sensor().linear());
    trans_sum += (r.T_tool_sensor.translation() - true_tool_sensor().translation()).norm();
  }
  return {rad2deg(rot_sum / trials), trans_sum / trials};
}

// The bar: 5 pairs from 5 robot positions, 1 mm sensor noise, 1000 trials.
TEST(CalibrationRig, RecoversTheMountWithinTheBar) {
  // Planned with the CAD mount (2 deg off the truth), as a real installation would be.
  const Iso3 nominal = make_pose(Vec3(0, 180, -40), Quat(Eigen::AngleAxisd(kPi, Vec3::UnitX())));
  const auto stations = robot_calibration_stations(Vec3(0, 0, 150), nominal);
  ASSERT_EQ(stations.size(), 5u);
  for (const auto& s : stations) {  // the object lies in the sensor's fan, 400..700 mm away
    const Vec3 p = (s.T_world_tool * true_tool_sensor()).inverse() * s.p_world;
    EXPECT_GT(p.x(), 250.0);
    EXPECT_LT(p.head<2>().norm(), 750.0);
  }
  const Errors e = mean_errors(stations, {1.0, 0.1});
  EXPECT_LE(e.rotation_deg, 0.3);
  EXPECT_LE(e.translation_mm, 2.0);
}

// The paper's own layout (box at 4 corners + centre, one robot pose ~1 m away) is less well
// conditioned: the rotation error, levered over the ~1 m to the points, dominates translation.
TEST(CalibrationRig, PaperLayoutIsWorseConditioned) {
  const auto stations = paper_calibration_stations({1100, 600}, 150, 150, scan_tool_pose());
  const Errors paper = mean_errors(stations, {1.0, 0.1});
  EXPECT_LE(paper.rotation_deg, 0.3);
  EXPECT_GT(paper.translation_mm, 2.0);
  EXPECT_LT(paper.translation_mm, 4.0);
}

}  // namespace
}  // namespace depal::sim
