#include "depal/sim/unload.hpp"

#include <cmath>
#include <limits>
#include <variant>

#include "depal/geometry/pose.hpp"

namespace depal::sim {

namespace {

double perception_since(const cell::FlowLog& log, size_t& seen) {
  double s = 0.0;
  for (; seen < log.steps().size(); ++seen) s += log.steps()[seen].perception_s;
  return s;
}

/// The box's horizontal axis closest to its long side (for the yaw check).
Vec3 long_axis(const OrientedBox& box, const Vec3& up_axis_index) {
  int best = -1;
  for (int k = 0; k < 3; ++k) {
    if (up_axis_index(k) > 0.5) continue;
    if (best < 0 || box.size_mm(k) > box.size_mm(best)) best = k;
  }
  return box.T_world_box.linear().col(best);
}

void score(PickRecord& rec, const Scene& scene) {
  rec.grasp_offset_mm = rec.grasp_yaw_error_deg = std::numeric_limits<double>::quiet_NaN();
  if (!rec.box) return;
  const OrientedBox& b = scene.boxes[static_cast<size_t>(*rec.box)].box;
  rec.grasp_offset_mm = (rec.T_pallet_grasp.translation() - top_face_centre(b)).norm();
  Vec3 up = Vec3::Zero();
  const Mat3 R = b.T_world_box.linear();
  int k_up = 0;
  for (int k = 1; k < 3; ++k)
    if (std::abs(R(2, k)) > std::abs(R(2, k_up))) k_up = k;
  up(k_up) = 1.0;
  // A square top (its two horizontal sides equal, 0.5 mm) maps onto itself by quarter turns.
  const int side_a = (k_up + 1) % 3, side_b = (k_up + 2) % 3;
  const bool square_top = std::abs(b.size_mm(side_a) - b.size_mm(side_b)) <= 0.5;
  const Vec3 a = square_top ? Vec3(R.col(side_a)) : long_axis(b, up);
  const Vec3 t = rec.T_pallet_grasp.linear().col(0);
  rec.grasp_yaw_error_deg = rad2deg(std::remainder(
      std::atan2(t.y(), t.x()) - std::atan2(a.y(), a.x()), square_top ? 0.5 * kPi : kPi));
  rec.grasp_yaw_error_deg = std::abs(rec.grasp_yaw_error_deg);
}

}  // namespace

Vec3 top_face_centre(const OrientedBox& box) {
  const Mat3 R = box.T_world_box.linear();
  int k = 0;
  for (int j = 1; j < 3; ++j)
    if (std::abs(R(2, j)) > std::abs(R(2, k))) k = j;
  const double sign = R(2, k) >= 0.0 ? 1.0 : -1.0;
  return box.centre() + sign * 0.5 * box.size_mm(k) * R.col(k);
}

UnloadResult unload(cell::PickService& flow, const cell::FlowLog& log, const cell::CellConfig& cell,
                    SimRobot& robot, SimGripper& gripper, Scene& scene,
                    const UnloadConfig& config) {
  UnloadResult out;
  size_t log_seen = 0;
  double last_clock = robot.clock_s();
  const Iso3 T_pallet_base = cell.T_base_pallet.inverse();
  for (int n = 0; n < config.max_picks; ++n) {
    std::vector<bool> before;
    for (const SceneBox& b : scene.boxes) before.push_back(b.present);
    const cell::NextPick next = flow.next_pick();
    if (std::holds_alternative<cell::PalletEmpty>(next)) {
      out.pallet_empty = true;
      break;
    }
    if (const auto* h = std::get_if<cell::HumanIntervention>(&next)) {
      ++out.interventions;
      out.intervention_reasons.push_back(h->reason);
      if (out.interventions >= config.max_interventions) break;
      continue;
    }
    const cell::Grasp& g = std::get<cell::Grasp>(next);
    PickRecord rec;
    rec.present_before = std::move(before);
    rec.T_pallet_grasp = T_pallet_base * g.T_base_tool;
    Iso3 above = g.T_base_tool;
    above.translation() += cell.T_base_pallet.linear() * Vec3(0, 0, cell.approach_mm);
    cell::GripResult grip;
    if (!robot.move_linear(above).ok || !robot.move_linear(g.T_base_tool).ok) {
      rec.reason = "robot refused the grasp approach";
    } else {
      robot.dwell(cell.gripper.grip_s);
      grip = gripper.grip();
      rec.vacuum_kpa = grip.vacuum_kpa;
      robot.move_linear(above);
      if (grip.holding) {
        const bool placed = robot.move_linear(cell.T_base_pallet * cell.T_pallet_place).ok;
        robot.dwell(cell.gripper.release_s);
        gripper.release();
        rec.ok = placed;
        rec.box = grip.object;
        if (!placed) rec.reason = "place pose refused";
      } else {
        rec.reason = grip.reason;
      }
    }
    flow.report_result(g.id, rec.ok, rec.vacuum_kpa);
    rec.perception_s = perception_since(log, log_seen);
    rec.cycle_s = robot.clock_s() - last_clock + rec.perception_s;
    last_clock = robot.clock_s();
    score(rec, scene);
    (rec.ok ? out.picked : out.failed) += 1;
    out.picks.push_back(std::move(rec));
  }
  out.perception_s = 0.0;
  for (const auto& s : log.steps()) out.perception_s += s.perception_s;
  out.robot_s = robot.clock_s();
  out.time_s = out.robot_s + out.perception_s;
  out.picks_per_hour = out.time_s > 0.0 ? 3600.0 * out.picked / out.time_s : 0.0;
  for (size_t i = 0; i < scene.boxes.size(); ++i)
    if (scene.boxes[i].present) out.left.push_back(static_cast<int>(i));
  return out;
}

}  // namespace depal::sim
