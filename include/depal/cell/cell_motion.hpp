#pragma once
// The safety gate between the flows and the robot: every target is checked against the workspace
// before it is sent, every refusal is logged with its reason, every move is logged with its pose.

#include <string>
#include <vector>

#include "depal/cell/cell_config.hpp"
#include "depal/cell/devices.hpp"
#include "depal/cell/flow_log.hpp"

namespace depal::cell {

/// Tool pose (pallet frame) with the tool z axis pointing straight down at p_pallet and the tool
/// x axis at yaw_rad about the pallet z axis.
Iso3 tool_down_pose(const Vec3& p_pallet, double yaw_rad);

class CellMotion {
 public:
  CellMotion(const CellConfig& config, Robot& robot, FlowLog& log);

  /// Why T_pallet_tool may not be sent (outside the workspace); empty when it may.
  std::string refusal(const Iso3& T_pallet_tool) const;
  /// Checks, moves and logs; false (logged as kRefuse) when refused by the check or the robot.
  bool move_tool(const Iso3& T_pallet_tool, const std::string& why);
  /// Moves so that the sensor (through the calibrated mount) reaches T_pallet_sensor.
  bool move_sensor(const Iso3& T_pallet_sensor, const std::string& why);

  Iso3 T_pallet_tool() const;    ///< current tool pose, pallet frame
  Iso3 T_pallet_sensor() const;  ///< current sensor pose through the calibrated mount
  Iso3 to_base(const Iso3& T_pallet_x) const { return config_.T_base_pallet * T_pallet_x; }
  Robot& robot() { return robot_; }
  FlowLog& log() { return log_; }
  void note(StepKind kind, std::string detail, int detections = 0, double perception_s = 0.0,
            std::vector<Vec3> points_pallet = {});

 private:
  const CellConfig& config_;
  Robot& robot_;
  FlowLog& log_;
};

}  // namespace depal::cell
