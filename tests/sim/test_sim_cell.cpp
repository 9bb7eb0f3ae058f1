#include <gtest/gtest.h>

#include "depal/cell/cell_motion.hpp"
#include "depal/geometry/pose.hpp"
#include "depal/sim/sim_cell.hpp"

namespace depal::sim {
namespace {

TEST(Trapezoid, TriangularAndCruisingProfiles) {
  // Short move: never reaches 2000 mm/s with 6000 mm/s^2 (needs 667 mm): t = 2 sqrt(d / a).
  EXPECT_NEAR(trapezoid_time_s(150.0, 2000.0, 6000.0), 2.0 * std::sqrt(150.0 / 6000.0), 1e-12);
  // Long move: d / v + v / a.
  EXPECT_NEAR(trapezoid_time_s(2000.0, 2000.0, 6000.0), 1.0 + 1.0 / 3.0, 1e-12);
  // Continuous at the switch, zero for no motion, monotonic.
  const double ramp = 2000.0 * 2000.0 / 6000.0;
  EXPECT_NEAR(trapezoid_time_s(ramp, 2000.0, 6000.0), 2.0 * 2000.0 / 6000.0, 1e-12);
  EXPECT_EQ(trapezoid_time_s(0.0, 2000.0, 6000.0), 0.0);
  double last = 0.0;
  for (double d = 10.0; d < 3000.0; d += 10.0) {
    const double t = trapezoid_time_s(d, 2000.0, 6000.0);
    EXPECT_GT(t, last);
    last = t;
  }
}

TEST(SimRobot, TimesEveryMoveAndRefusesOutsideTheWorkspace) {
  const auto cell = cell::CellConfig::paper_setup();
  const Iso3 start = make_pose(Vec3(1000, 0, 1000), Quat::Identity());
  SimRobot robot(cell.workspace, cell.motion, start);
  const Iso3 target = make_pose(Vec3(1000, 500, 1000), Quat::Identity());
  const auto m = robot.move_linear(target);
  ASSERT_TRUE(m.ok);
  EXPECT_NEAR(m.duration_s, trapezoid_time_s(500.0, 2000.0, 6000.0) + cell.motion.settle_s, 1e-12);
  EXPECT_NEAR(robot.clock_s(), m.duration_s, 1e-12);
  // A pure rotation of 90 deg is timed by the rotational limits.
  const auto r = robot.move_linear(
      make_pose(Vec3(1000, 500, 1000), Quat(Eigen::AngleAxisd(kPi / 2, Vec3::UnitZ()))));
  EXPECT_NEAR(r.duration_s,
              trapezoid_time_s(kPi / 2, deg2rad(180.0), deg2rad(540.0)) + cell.motion.settle_s,
              1e-9);
  const auto out = robot.move_linear(make_pose(Vec3(5000, 0, 1000), Quat::Identity()));
  EXPECT_FALSE(out.ok);
  EXPECT_NE(out.reason.find("outside the workspace"), std::string::npos);
  EXPECT_TRUE(robot.pose().translation().isApprox(Vec3(1000, 500, 1000)));
  Iso3 nan = target;
  nan.translation().x() = std::nan("");
  EXPECT_FALSE(robot.move_linear(nan).ok);
}

struct Rig {
  cell::CellConfig cell = cell::CellConfig::paper_setup();
  Scene scene;
  SimRobot robot{cell.workspace, cell.motion,
                 cell.T_base_pallet* cell::tool_down_pose(Vec3(0, 0, 600), 0)};
  SimGripper gripper{cell.gripper, CellTruth::from(cell), robot, scene};
  Rig() {
    SceneBox a;  // 350 x 250 x 150 box at the pallet centre
    a.box.size_mm = Vec3(350, 250, 150);
    a.box.T_world_box.translation() = Vec3(0, 0, 75);
    SceneBox b = a;  // a second one on top of it, shifted
    b.box.T_world_box.translation() = Vec3(60, 0, 225);
    scene.boxes = {a, b};
  }
  void tool_at(const Vec3& p, double yaw = 0) {
    ASSERT_TRUE(robot.move_linear(cell.T_base_pallet * cell::tool_down_pose(p, yaw)).ok);
  }
};

TEST(SimGripper, VacuumFollowsTheCupAreaOnTheFace) {
  Rig rig;
  rig.scene.boxes[1].present = false;
  rig.tool_at(Vec3(0, 0, 150));
  EXPECT_NEAR(rig.gripper.vacuum_kpa(), rig.cell.gripper.max_vacuum_kpa, 1e-9);
  // Cup centred on the box edge x = 175: half on the face -> far below the threshold.
  rig.tool_at(Vec3(175, 0, 150));
  EXPECT_NEAR(rig.gripper.contact().second, 0.5, 0.05);
  EXPECT_LT(rig.gripper.vacuum_kpa(), 5.0);
  // 20 mm above the face: no contact at all.
  rig.tool_at(Vec3(0, 0, 170));
  EXPECT_EQ(rig.gripper.vacuum_kpa(), 0.0);
  // Monotonic as the cup slides off the face.
  double last = 1e9;
  for (double x = 100; x <= 240; x += 10) {
    rig.tool_at(Vec3(x, 0, 150));
    const double v = rig.gripper.vacuum_kpa();
    EXPECT_LE(v, last + 1e-9);
    last = v;
  }
}

TEST(SimGripper, LiftRemovesTheBoxButNotOneThatIsHeldDown) {
  Rig rig;
  // Box 1 (x from -115 to 235) rests on box 0; the cup seals on box 0's free end.
  rig.tool_at(Vec3(-130, 0, 150));
  const auto held_down = rig.gripper.grip();
  EXPECT_FALSE(held_down.holding);
  EXPECT_NE(held_down.reason.find("carries box 1"), std::string::npos) << held_down.reason;
  EXPECT_TRUE(rig.scene.boxes[0].present);
  rig.tool_at(Vec3(60, 0, 300));  // top of box 1
  const auto g = rig.gripper.grip();
  ASSERT_TRUE(g.holding) << g.reason;
  EXPECT_EQ(g.object, 1);
  EXPECT_FALSE(rig.scene.boxes[1].present);
  rig.gripper.release();
  EXPECT_FALSE(rig.gripper.held());
  rig.tool_at(Vec3(0, 0, 300));  // nothing there any more
  const auto none = rig.gripper.grip();
  EXPECT_FALSE(none.holding);
  EXPECT_NE(none.reason.find("no seal"), std::string::npos);
}

TEST(SimLineScanner, ScansFromTheTruePoseOfTheMount) {
  Rig rig;
  CellTruth truth = CellTruth::from(rig.cell);
  truth.T_tool_sensor.translation() += Vec3(0, 0, 5);  // mount differs from the belief
  SimLineScanner scanner(LmsConfig::lms200_paper(), truth, rig.robot, rig.scene);
  EXPECT_TRUE(
      (scanner.T_pallet_sensor().translation() -
       (rig.cell.T_base_pallet.inverse() * rig.robot.pose() * truth.T_tool_sensor).translation())
          .norm() < 1e-9);
  EXPECT_DOUBLE_EQ(scanner.scan_time_s(), 0.013);
  EXPECT_EQ(scanner.scan().beams.size(), 401u);
}

}  // namespace
}  // namespace depal::sim
