#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "depal/algorithms/grasp2d.hpp"
#include "depal/geometry/pose.hpp"

namespace depal::algo {
namespace {

// A corner at (600, 0) with sides at -45 and +45 deg: x_c x y_c = +z picks x_c at -45 deg.
Corner corner(double seen_a, double seen_b) {
  Corner c;
  c.position = Vec2(600, 0);
  c.side_rad = {deg2rad(45.0), deg2rad(-45.0)};  // deliberately in the "wrong" order
  c.side_length_mm = {seen_a, seen_b};
  c.magnitude_rad = deg2rad(90.0);
  return c;
}

GraspConfig box(double l, double w, double h) {
  GraspConfig g;
  g.box_size_mm = Vec3(l, w, h);
  return g;
}

TEST(Grasp2d, CornerFrameAndCasePoints) {
  const auto p = plan_grasp(corner(100, 100), box(250, 400, 150));  // L, W sorted on use
  EXPECT_DOUBLE_EQ(p.length_mm, 400.0);
  EXPECT_DOUBLE_EQ(p.width_mm, 250.0);
  const Vec3 x = p.T_sensor_corner.linear().col(0), y = p.T_sensor_corner.linear().col(1);
  const double s = std::sqrt(0.5);
  EXPECT_NEAR((x - Vec3(s, -s, 0)).norm(), 0.0, 1e-12);  // the -45 deg side
  EXPECT_NEAR((y - Vec3(s, s, 0)).norm(), 0.0, 1e-12);
  EXPECT_NEAR(x.cross(y).z(), 1.0, 1e-12);
  // The corner frame sits on the box top: H / 2 above the scan plane.
  EXPECT_NEAR((p.T_sensor_corner.translation() - Vec3(600, 0, 75)).norm(), 0.0, 1e-12);
  // Case A: (W/2, L/2); case B: (L/2, W/2) in C.
  const Vec3 c0(600, 0, 75);
  EXPECT_NEAR((p.grasp_a_sensor - (c0 + 125.0 * x + 200.0 * y)).norm(), 0.0, 1e-9);
  EXPECT_NEAR((p.grasp_b_sensor - (c0 + 200.0 * x + 125.0 * y)).norm(), 0.0, 1e-9);
  // The test pad straddles the x_c = W edge of case A, half a width in.
  EXPECT_NEAR((p.test_sensor - (c0 + 250.0 * x + 125.0 * y)).norm(), 0.0, 1e-9);
  EXPECT_TRUE(p.test_possible);
  EXPECT_FALSE(p.known_case);
}

TEST(Grasp2d, CaseFromSeenSideLengths) {
  // side_rad[1] (-45 deg) is x_c: its seen length is side_length_mm[1].
  EXPECT_EQ(plan_grasp(corner(100, 390), box(400, 250, 150)).known_case, GraspCase::kB);
  EXPECT_EQ(plan_grasp(corner(390, 100), box(400, 250, 150)).known_case, GraspCase::kA);
  EXPECT_FALSE(plan_grasp(corner(390, 390), box(400, 250, 150)).known_case);  // both run on
  EXPECT_FALSE(plan_grasp(corner(260, 100), box(400, 250, 150)).known_case);  // within margin
}

TEST(Grasp2d, ToolFrameChainAndTestability) {
  const auto p = plan_grasp(corner(100, 100), box(400, 250, 150));
  Iso3 T_tool_sensor = Iso3::Identity();
  T_tool_sensor.linear() = rot_z(deg2rad(90.0));
  T_tool_sensor.translation() = Vec3(10, -20, 300);
  for (auto c : {GraspCase::kA, GraspCase::kB}) {
    const Vec3 expected = T_tool_sensor * p.grasp_sensor(c);
    EXPECT_NEAR((grasp_in_tool(T_tool_sensor, p, c) - expected).norm(), 0.0, 1e-9);
  }
  // Nearly square boxes: the pad cannot tell the cases apart.
  EXPECT_FALSE(plan_grasp(corner(100, 100), box(300, 280, 150)).test_possible);
  EXPECT_THROW(plan_grasp(corner(100, 100), box(0, 250, 150)), std::invalid_argument);
}

TEST(Grasp2d, VacuumDecision) {
  const VacuumTestConfig cfg;
  EXPECT_EQ(orientation_from_vacuum(55.0, cfg), GraspCase::kB);  // sealed on the top
  EXPECT_EQ(orientation_from_vacuum(5.0, cfg), GraspCase::kA);   // leaking over the edge
  EXPECT_FALSE(orientation_from_vacuum(25.0, cfg));              // ambiguous: no guess
  EXPECT_FALSE(orientation_from_vacuum(std::numeric_limits<double>::quiet_NaN(), cfg));
}

}  // namespace
}  // namespace depal::algo
