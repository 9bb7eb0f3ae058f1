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
  constexpr double kContactMm = 8.0;                // cup lip compliance along the face normal
  const double kMaxTilt = std::cos(deg2rad(10.0));  // the cup bellows follow this much tilt
  constexpr int kGrid = 15;
  int best = -1;
  double best_f = 0.0;
  for (size_t i = 0; i < scene_.boxes.size(); ++i) {
    const SceneBox& sb = scene_.boxes[i];
    if (!sb.present) continue;
    // The box's upward face: axis k with the largest vertical component.
    const Mat3 R = sb.box.T_world_box.linear();
    int k = 0;
    for (int j = 1; j < 3; ++j)
      if (std::abs(R(2, j)) > std::abs(R(2, k))) k = j;
    const double sign = R(2, k) >= 0.0 ? 1.0 : -1.0;
    const Vec3 normal = sign * R.col(k);
    if (-T_pallet_tool.linear().col(2).dot(normal) < kMaxTilt) continue;
    const Iso3 T_box_tool = sb.box.T_world_box.inverse() * T_pallet_tool;
    const Vec3 h = sb.box.half();
    if (std::abs((T_box_tool.translation())(k)-sign * h(k)) > kContactMm) continue;
    int on = 0;
    for (int u = 0; u < kGrid; ++u)
      for (int v = 0; v < kGrid; ++v) {
        const Vec2 q = config_.cup_size_mm * (Vec2(u + 0.5, v + 0.5) / kGrid - Vec2(0.5, 0.5));
        const Vec3 p = T_box_tool * Vec3(q.x(), q.y(), 0.0);
        bool inside = true;
        for (int a = 0; a < 3; ++a)
          if (a != k) inside = inside && std::abs(p(a)) <= h(a);
        on += inside;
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

SimSweepScanner::SimSweepScanner(const LmsConfig& lms, const CellTruth& truth,
                                 const Iso3& T_tool_sensor_believed, const cell::Robot& robot,
                                 const Scene& scene)
    : lms_(lms),
      truth_(truth),
      T_tool_sensor_believed_(T_tool_sensor_believed),
      robot_(robot),
      scene_(scene) {}

OrganizedCloud SimSweepScanner::sweep(double length_mm, double step_mm) {
  const Iso3 T_base_pallet_inv = truth_.T_base_pallet.inverse();
  const Iso3 T_true = T_base_pallet_inv * robot_.pose() * truth_.T_tool_sensor;
  const Iso3 T_believed = T_base_pallet_inv * robot_.pose() * T_tool_sensor_believed_;
  SweepConfig config;
  config.lms = lms_;
  config.lms.seed = lms_.seed + static_cast<std::uint64_t>(sweeps_++);  // fresh noise per sweep
  config.start_world = T_true.translation();
  config.direction_world = T_true.linear().col(2);
  config.length_mm = length_mm;
  config.line_spacing_mm = step_mm;
  SweepSensor sensor(config);
  SweepScan scan = sensor.scan(scene_);
  // Row r was taken with the sensor moved r * step along its z: same offset for the belief.
  for (int r = 0; r < scan.cloud.height; ++r) {
    Iso3 believed = T_believed;
    believed.translation() += (r * step_mm) * T_believed.linear().col(2);
    const Iso3 T_fix = believed * scan.T_world_sensor[static_cast<size_t>(r)].inverse();
    for (int c = 0; c < scan.cloud.width; ++c) {
      Vec3& p = scan.cloud.at(r, c);
      if (OrganizedCloud::valid(p)) p = T_fix * p;
    }
  }
  return std::move(scan.cloud);
}

namespace {

LmsConfig seeded(LmsConfig c, std::uint64_t seed) {
  c.seed = seed;
  return c;
}

Iso3 start_pose(const cell::CellConfig& c) {
  Iso3 T = c.T_base_pallet * c.T_pallet_place;
  T.translation() += c.T_base_pallet.linear() * Vec3(0.0, 0.0, c.approach_mm);
  return T;
}

}  // namespace

SimCell::SimCell(const cell::CellConfig& config_in, Scene scene_in, const CellTruth& truth_in,
                 std::uint64_t seed)
    : config(config_in),
      truth(truth_in),
      scene(std::move(scene_in)),
      robot(config.workspace, config.motion, start_pose(config)),
      gripper(config.gripper, truth, robot, scene),
      line_scanner(seeded(LmsConfig::lms200_paper(), seed), truth, robot, scene),
      sweep_scanner(seeded(SweepConfig::default_lms(), seed + 7919), truth, config.T_tool_sensor,
                    robot, scene) {}

void SimCell::record_sweep(const algo::Detect3dResult& result, const cell::SweepView& view,
                           const std::shared_ptr<const algo::ModelDatabase>& db) {
  SweepRecord r{view, result, db};  // copied first: the arguments may be a record cleared below
  r.result.cloud_detect = OrganizedCloud{};
  r.result.edges = algo::EdgeMap{};
  int present = 0;
  for (const SceneBox& b : scene.boxes) present += b.present;
  if (present != recorded_present_) sweeps_of_scene.clear();  // a box was lifted since
  recorded_present_ = present;
  sweeps_of_scene.push_back(std::move(r));
}

}  // namespace depal::sim
