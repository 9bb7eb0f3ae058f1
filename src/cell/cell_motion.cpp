#include "depal/cell/cell_motion.hpp"

#include <cstdio>

#include "depal/geometry/pose.hpp"

namespace depal::cell {

namespace {

std::string format_mm(const Vec3& p) {
  char buf[96];
  std::snprintf(buf, sizeof buf, "(%.1f, %.1f, %.1f) mm", p.x(), p.y(), p.z());
  return buf;
}

}  // namespace

Iso3 tool_down_pose(const Vec3& p_pallet, double yaw_rad) {
  Iso3 T = Iso3::Identity();
  T.linear() = rot_z(yaw_rad) * Eigen::AngleAxisd(kPi, Vec3::UnitX()).toRotationMatrix();
  T.translation() = p_pallet;
  return T;
}

CellMotion::CellMotion(const CellConfig& config, Robot& robot, FlowLog& log)
    : config_(config), robot_(robot), log_(log) {}

std::string CellMotion::refusal(const Iso3& T_pallet_tool) const {
  const Vec3 p_base = to_base(T_pallet_tool).translation();
  if (!p_base.allFinite()) return "target is not finite";
  if (!config_.workspace.contains(p_base))
    return "target " + format_mm(p_base) + " (base frame) is outside the workspace";
  return {};
}

void CellMotion::note(StepKind kind, std::string detail, int detections, double perception_s,
                      std::vector<Vec3> points_pallet) {
  FlowStep s;
  s.kind = kind;
  s.clock_s = robot_.clock_s();
  s.T_base_tool = robot_.pose();
  s.detections = detections;
  s.perception_s = perception_s;
  s.detail = std::move(detail);
  s.points_pallet = std::move(points_pallet);
  log_.add(std::move(s));
}

bool CellMotion::move_tool(const Iso3& T_pallet_tool, const std::string& why) {
  std::string reason = refusal(T_pallet_tool);
  if (reason.empty()) {
    const MoveResult m = robot_.move_linear(to_base(T_pallet_tool));
    if (m.ok) {
      note(StepKind::kMove,
           why + ": tool to " + format_mm(T_pallet_tool.translation()) + " (pallet frame)");
      return true;
    }
    reason = "robot refused: " + m.reason;
  }
  note(StepKind::kRefuse, why + ": " + reason);
  return false;
}

bool CellMotion::move_sensor(const Iso3& T_pallet_sensor, const std::string& why) {
  return move_tool(T_pallet_sensor * config_.T_tool_sensor.inverse(), why);
}

Iso3 CellMotion::T_pallet_tool() const {
  return config_.T_base_pallet.inverse() * robot_.pose();
}

Iso3 CellMotion::T_pallet_sensor() const {
  return T_pallet_tool() * config_.T_tool_sensor;
}

}  // namespace depal::cell
