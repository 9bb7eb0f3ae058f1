#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "depal/cell/cell_motion.hpp"

namespace depal::cell {
namespace {

class MockRobot : public Robot {
 public:
  MOCK_METHOD(Iso3, pose, (), (const, override));
  MOCK_METHOD(MoveResult, move_linear, (const Iso3&), (override));
  MOCK_METHOD(double, clock_s, (), (const, override));
  MOCK_METHOD(void, dwell, (double), (override));
};

using ::testing::_;
using ::testing::Return;

TEST(ToolDownPose, PointsTheToolStraightDown) {
  const Iso3 T = tool_down_pose(Vec3(1, 2, 3), 0.5);
  EXPECT_TRUE(T.linear().col(2).isApprox(-Vec3::UnitZ()));
  EXPECT_NEAR(std::atan2(T.linear()(1, 0), T.linear()(0, 0)), 0.5, 1e-12);
  EXPECT_NEAR(T.linear().determinant(), 1.0, 1e-12);
  EXPECT_EQ(T.translation(), Vec3(1, 2, 3));
}

TEST(CellMotion, RefusesTargetsOutsideTheWorkspaceWithoutMovingAndLogsWhy) {
  const CellConfig c = CellConfig::paper_setup();
  ::testing::NiceMock<MockRobot> robot;
  FlowLog log;
  CellMotion motion(c, robot, log);
  ON_CALL(robot, pose()).WillByDefault(Return(Iso3::Identity()));
  ON_CALL(robot, clock_s()).WillByDefault(Return(0.0));
  EXPECT_CALL(robot, move_linear(_)).Times(1).WillOnce(Return(MoveResult{true, "", 0.5}));
  EXPECT_TRUE(motion.move_tool(tool_down_pose(Vec3(0, 0, 300), 0), "inside"));
  EXPECT_FALSE(motion.move_tool(tool_down_pose(Vec3(0, 0, 5000), 0), "too high"));
  ASSERT_EQ(log.steps().size(), 2u);
  EXPECT_EQ(log.steps()[0].kind, StepKind::kMove);
  EXPECT_EQ(log.steps()[1].kind, StepKind::kRefuse);
  EXPECT_NE(log.steps()[1].detail.find("too high: target"), std::string::npos);
  EXPECT_NE(log.steps()[1].detail.find("outside the workspace"), std::string::npos);
  EXPECT_STREQ(to_string(log.steps()[1].kind), "refuse");
}

TEST(CellMotion, RobotRefusalIsLoggedToo) {
  const CellConfig c = CellConfig::paper_setup();
  ::testing::NiceMock<MockRobot> robot;
  FlowLog log;
  CellMotion motion(c, robot, log);
  ON_CALL(robot, pose()).WillByDefault(Return(Iso3::Identity()));
  EXPECT_CALL(robot, move_linear(_)).WillOnce(Return(MoveResult{false, "joint limit", 0.0}));
  EXPECT_FALSE(motion.move_tool(tool_down_pose(Vec3(0, 0, 300), 0), "grasp"));
  EXPECT_EQ(log.steps().back().detail, "grasp: robot refused: joint limit");
}

}  // namespace
}  // namespace depal::cell
