#include "depal/sim/sim_cell.hpp"

#include <cmath>
#include <cstdio>

#include "depal/geometry/pose.hpp"

namespace depal::sim {

double trapezoid_time_s(double distance, double speed, double accel) {
  if (distance <= 0.0) return 0.0;
  const double ramp = speed * speed / accel;  // distance spent accelerating plus braking
  if (distance <= ramp) return 2.0 * std::sqrt(distance / accel);
  return distance / speed + speed / accel;
}

SimRobot::SimRobot(const cell::Workspace& workspace, const cell::MotionLimits& limits,
                   const Iso3& T_base_tool_start)
    : workspace_(workspace), limits_(limits), pose_(T_base_tool_start) {}

double SimRobot::move_time_s(const Iso3& T) const {
  const double d = (T.translation() - pose_.translation()).norm();
  const double a = rotation_angle_between(pose_.linear(), T.linear());
  // Position and orientation are interpolated together: the slower of the two sets the time.
  return std::max(trapezoid_time_s(d, limits_.speed_mm_s, limits_.accel_mm_s2),
                  trapezoid_time_s(a, limits_.rot_speed_rad_s, limits_.rot_accel_rad_s2)) +
         limits_.settle_s;
}

cell::MoveResult SimRobot::move_linear(const Iso3& T) {
  cell::MoveResult r;
  if (!T.matrix().allFinite()) {
    r.reason = "target is not finite";
    return r;
  }
  if (!workspace_.contains(T.translation())) {
    char buf[160];
    std::snprintf(buf, sizeof buf, "target (%.1f, %.1f, %.1f) mm is outside the workspace",
                  T.translation().x(), T.translation().y(), T.translation().z());
    r.reason = buf;
    return r;
  }
  r.ok = true;
  r.duration_s = move_time_s(T);
  clock_s_ += r.duration_s;
  pose_ = T;
  return r;
}

SimGripper::SimGripper(const cell::GripperConfig& config, const CellTruth& truth,
                       const cell::Robot& robot, Scene& scene)
    : config_(config), truth_(truth), robot_(robot), scene_(scene) {}

std::pair<int, double> SimGripper::contact() const {
  const Iso3 T_pallet_tool = truth_.T_base_pallet.inverse() * robot_.pose();
  const Vec3 tip = T_pallet_tool.translation();
  constexpr double kContactMm = 8.0;  // cup lip compliance
  constexpr int kGrid = 15;
  int best = -1;
  double best_f = 0.0;
  for (size_t i = 0; i < scene_.boxes.size(); ++i) {
    const SceneBox& sb = scene_.boxes[i];
    if (!sb.present) continue;
    double top = -1e300;
    for (const Vec3& c : sb.box.corners_world()) top = std::max(top, c.z());
    if (std::abs(tip.z() - top) > kContactMm) continue;
    int on = 0;
    for (int u = 0; u < kGrid; ++u)
      for (int v = 0; v < kGrid; ++v) {
        const Vec2 q = config_.cup_size_mm * (Vec2(u + 0.5, v + 0.5) / kGrid - Vec2(0.5, 0.5));
        Vec3 p = T_pallet_tool * Vec3(q.x(), q.y(), 0.0);
        p.z() = top - 1.0;  // just under the top face
        on += sb.box.contains(p);
      }
    const double f = static_cast<double>(on) / (kGrid * kGrid);
    if (f > best_f) {
      best_f = f;
      best = static_cast<int>(i);
    }
  }
  return {best, best_f};
}

double SimGripper::vacuum_kpa() {
  const double f = contact().second;
  return config_.max_vacuum_kpa * std::pow(f, 6.0);
}

cell::GripResult SimGripper::grip() {
  cell::GripResult r;
  const auto [index, f] = contact();
  r.vacuum_kpa = config_.max_vacuum_kpa * std::pow(f, 6.0);
  char buf[200];
  if (index < 0 || r.vacuum_kpa < config_.vacuum_threshold_kpa) {
    std::snprintf(buf, sizeof buf,
                  "no seal: vacuum %.1f kPa < %.1f kPa (%.0f%% of the cup on a face)", r.vacuum_kpa,
                  config_.vacuum_threshold_kpa, 100.0 * f);
    r.reason = buf;
    return r;
  }
  const std::vector<int> above = scene_.boxes_on_top_of(index);
  if (!above.empty()) {
    std::snprintf(buf, sizeof buf, "box %d carries box %d: it cannot be lifted", index, above[0]);
    r.reason = buf;
    return r;
  }
  r.holding = true;
  r.object = index;
  held_ = index;
  scene_.boxes[static_cast<size_t>(index)].present = false;  // lifted out of the scene
  return r;
}

SimLineScanner::SimLineScanner(const LmsConfig& config, const CellTruth& truth,
                               const cell::Robot& robot, const Scene& scene)
    : lms_(config), truth_(truth), robot_(robot), scene_(scene) {}

Iso3 SimLineScanner::T_pallet_sensor() const {
  return truth_.T_base_pallet.inverse() * robot_.pose() * truth_.T_tool_sensor;
}

PolarScan SimLineScanner::scan() {
  return lms_.scan(scene_, T_pallet_sensor());
}

}  // namespace depal::sim
