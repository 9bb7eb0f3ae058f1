#include "depal/sim/eval_cell.hpp"

#include <cctype>
#include <cmath>
#include <cstdio>
#include <random>
#include <variant>

#include "depal/algorithms/calibration.hpp"
#include "depal/geometry/pose.hpp"
#include "depal/sim/calibration_rig.hpp"
#include "depal/sim/eval3d.hpp"
#include "depal/sim/truth3d.hpp"

namespace depal::sim {

namespace {

/// The mount the installation really has: 2 deg and a few mm off the CAD mount.
Iso3 true_mount(const cell::CellConfig& cad) {
  Iso3 T = cad.T_tool_sensor;
  T.linear() = T.linear() *
               Eigen::AngleAxisd(deg2rad(2.0), Vec3(0.3, 1.0, 0.2).normalized()).toRotationMatrix();
  T.translation() += Vec3(3.0, -4.0, 2.0);
  return T;
}

/// The reason with its numbers replaced by N, so that reasons of one kind count together.
std::string kind_of(const std::string& why) {
  std::string out;
  for (size_t i = 0; i < why.size(); ++i) {
    const bool digit = std::isdigit(static_cast<unsigned char>(why[i])) ||
                       (why[i] == '.' && !out.empty() && out.back() == 'N');
    if (!digit)
      out += why[i];
    else if (out.empty() || out.back() != 'N')
      out += 'N';
  }
  return out;
}

struct Stats {
  double sum = 0, sum2 = 0, max = 0;
  int n = 0;
  void add(double v) {
    sum += v;
    sum2 += v * v;
    max = std::max(max, v);
    ++n;
  }
  double mean() const { return n ? sum / n : 0.0; }
  double std() const { return n > 1 ? std::sqrt(std::max(0.0, sum2 / n - mean() * mean())) : 0.0; }
};

/// How far the detector got with a box (higher = further), by LeftBox::reason.
int progress(const std::string& reason) {
  if (reason == "verified_not_grasped") return 6;
  if (reason == "verified_off_pose") return 5;
  if (reason.rfind("rejected_", 0) == 0) return 4;
  if (reason == "no_hypothesis") return 3;
  if (reason == "no_vertex") return 2;
  return 1;
}

}  // namespace

std::vector<LeftBox> explain_left_boxes(const SimCell& cell) {
  const Scene& scene = cell.scene;
  // Ground truth (what each sweep could see of every box) per recorded sweep.
  std::vector<std::vector<BoxTruth>> truths;
  for (const SweepRecord& r : cell.sweeps_of_scene) {
    SweepConfig sc;
    sc.start_world = r.view.T_pallet_sensor_start.translation();
    sc.direction_world = r.view.motion();
    sc.length_mm = r.view.length_mm;
    sc.line_spacing_mm = cell.config.sweep_step_mm;
    const SweepSensor sensor(sc);
    truths.push_back(compute_truth(scene, [&](const Vec3& p) { return sensor.viewpoint(p); }));
  }
  std::vector<LeftBox> out;
  for (size_t i = 0; i < scene.boxes.size(); ++i) {
    if (!scene.boxes[i].present) continue;
    LeftBox left;
    left.index = static_cast<int>(i);
    const std::vector<int> above = scene.boxes_on_top_of(static_cast<int>(i));
    if (!above.empty()) {
      left.reason = "under_another_box";
      left.detail = "box " + std::to_string(above.front()) + " lies on it";
      out.push_back(std::move(left));
      continue;
    }
    left.reason = "no_detector_record";
    for (size_t k = 0; k < cell.sweeps_of_scene.size(); ++k) {
      const SweepRecord& r = cell.sweeps_of_scene[k];
      const BoxTruth* truth = nullptr;
      for (const BoxTruth& t : truths[k])
        if (t.index == left.index) truth = &t;
      if (!truth) continue;
      std::string reason, detail;
      for (const algo::DetectedBox& d : r.result.boxes) {
        const DetectionError e = detection_error(d, *truth);
        if (e.centre_mm <= MatchConfig{}.max_centre_error_mm &&
            e.rotation_deg <= MatchConfig{}.max_rotation_error_deg) {
          reason = "verified_not_grasped";
          detail = d.reason;
        }
      }
      if (reason.empty()) {
        reason = miss_reason(*truth, r.result, *r.db, MatchConfig{}, &detail);
        if (detail.rfind(reason + ": ", 0) == 0) detail.erase(0, reason.size() + 2);
      }
      if (left.reason != "no_detector_record" && progress(reason) <= progress(left.reason))
        continue;
      const Vec3 m = r.view.motion();
      char view[64];
      std::snprintf(view, sizeof view, " (sweep at %.0f deg)", rad2deg(std::atan2(m.y(), m.x())));
      left.reason = reason;
      left.detail = detail + view;
    }
    out.push_back(std::move(left));
  }
  return out;
}

PalletEval evaluate_pallets(PalletMode mode, int count, std::uint64_t seed,
                            const Perception& perception,
                            const std::vector<algo::BoxModel>& models_3d) {
  PalletEval e;
  Stats offset, yaw, cycle;
  double time = 0.0, perception_s = 0.0;
  for (int i = 0; i < count; ++i) {
    const Scene scene = random_pallet(mode, seed + static_cast<std::uint64_t>(i), models_3d);
    const cell::CellConfig c = fit_cell_to_scene(cell::CellConfig::paper_setup(), scene, mode);
    SimRun finished;
    const UnloadResult r = run_pallet(mode, c, scene, CellTruth::from(c), perception,
                                      seed + static_cast<std::uint64_t>(i), &finished);
    if (mode == PalletMode::sweep3d)
      for (const cell::FlowStep& st : finished.log->steps()) {
        e.sweeps += st.kind == cell::StepKind::kScan;
        e.image_reuses += st.kind == cell::StepKind::kResult &&
                          st.detail.find("the image is re-used") != std::string::npos;
        const bool probe =
            st.kind == cell::StepKind::kTest && st.detail.find("joint probe") != std::string::npos;
        e.joint_probes += probe;
        e.joint_probe_leaks += probe && st.detail.find("leaking") != std::string::npos;
        e.probed_picks += st.kind == cell::StepKind::kChoice &&
                          st.detail.find("the joint probe ruled out") != std::string::npos;
      }
    for (const LeftBox& l : mode == PalletMode::sweep3d ? explain_left_boxes(*finished.cell)
                                                        : std::vector<LeftBox>{}) {
      ++e.left_reasons[l.reason];
      e.left_details.push_back("seed " + std::to_string(seed + static_cast<std::uint64_t>(i)) +
                               " box " + std::to_string(l.index) + ": " + l.reason + ": " +
                               l.detail);
    }
    ++e.pallets;
    e.boxes += static_cast<int>(scene.boxes.size());
    e.picked += r.picked;
    e.failed += r.failed;
    e.left += static_cast<int>(r.left.size());
    e.pallets_cleared += r.left.empty();
    e.interventions += r.interventions;
    for (const std::string& why : r.intervention_reasons) ++e.intervention_reasons[kind_of(why)];
    for (const PickRecord& p : r.picks) {
      e.held_down_attempts += p.reason.find("cannot be lifted") != std::string::npos;
      cycle.add(p.cycle_s);
      if (!p.ok || !std::isfinite(p.grasp_offset_mm)) continue;
      offset.add(p.grasp_offset_mm);
      yaw.add(p.grasp_yaw_error_deg);
      e.off_face_grasps += p.grasp_offset_mm > 15.0;
    }
    time += r.time_s;
    perception_s += r.perception_s;
  }
  e.offset_mean_mm = offset.mean();
  e.offset_max_mm = offset.max;
  e.yaw_error_mean_deg = yaw.mean();
  e.yaw_error_max_deg = yaw.max;
  e.cycle_mean_s = cycle.mean();
  e.picks_per_hour = time > 0 ? 3600.0 * e.picked / time : 0.0;
  e.perception_per_pick_ms = cycle.n ? 1e3 * perception_s / cycle.n : 0.0;
  e.perception_fraction = time > 0 ? perception_s / time : 0.0;
  return e;
}

CalibrationEval evaluate_calibration(int trials, std::uint64_t seed) {
  const cell::CellConfig cad = cell::CellConfig::paper_setup();
  const Iso3 truth = true_mount(cad);
  const auto stations = robot_calibration_stations(Vec3(0.0, 0.0, 150.0), cad.T_tool_sensor);
  std::mt19937_64 rng(seed);
  CalibrationEval e;
  Stats rot, trans, rms;
  for (int k = 0; k < trials; ++k) {
    const CalibrationPairs p = simulate_calibration(stations, truth, {1.0, 0.1}, rng);
    const auto r = algo::calibrate_sensor_to_tool(p.p_sensor, p.p_tool);
    ++e.trials;
    if (!r.ok) {
      ++e.refused;
      continue;
    }
    rot.add(rad2deg(rotation_angle_between(r.T_tool_sensor.linear(), truth.linear())));
    trans.add((r.T_tool_sensor.translation() - truth.translation()).norm());
    rms.add(r.rms_mm);
  }
  e.rotation_mean_deg = rot.mean();
  e.rotation_max_deg = rot.max;
  e.translation_mean_mm = trans.mean();
  e.translation_max_mm = trans.max;
  e.rms_mean_mm = rms.mean();
  return e;
}

Table3Eval evaluate_table3(const Perception& perception, std::uint64_t seed,
                           int measurements_per_position) {
  const cell::CellConfig cad = cell::CellConfig::paper_setup();
  const Iso3 mount = true_mount(cad);
  const auto stations = robot_calibration_stations(Vec3(0.0, 0.0, 150.0), cad.T_tool_sensor);
  std::mt19937_64 rng(seed);
  Table3Eval e;
  Stats all_pos, all_rot, cal_rot, cal_trans;
  int k = 0;
  for (const double y : {-120.0, 0.0, 120.0})
    for (const double x : {-350.0, -175.0, 0.0, 175.0, 350.0}) {
      Table3Row row;
      row.position_mm = Vec2(x, y);
      Stats pos, rot;
      Scene scene;
      SceneBox b;
      b.box.size_mm = Vec3(350.0, 250.0, 150.0);
      b.box.T_world_box = make_pose(Vec3(x, y, 75.0), Quat::Identity());
      scene.boxes.push_back(b);
      for (int m = 0; m < measurements_per_position; ++m, ++k) {
        const CalibrationPairs p = simulate_calibration(stations, mount, {1.0, 0.1}, rng);
        const auto cal = algo::calibrate_sensor_to_tool(p.p_sensor, p.p_tool);
        cell::CellConfig believed = fit_cell_to_scene(cad, scene, PalletMode::layer2d);
        believed.max_heap_height_mm = 150.0;  // one layer: the first scan cuts the box
        believed.T_tool_sensor = cal.T_tool_sensor;
        cal_rot.add(rad2deg(rotation_angle_between(cal.T_tool_sensor.linear(), mount.linear())));
        cal_trans.add((cal.T_tool_sensor.translation() - mount.translation()).norm());
        CellTruth truth = CellTruth::from(believed);
        truth.T_tool_sensor = mount;
        SimRun run = make_sim_run(PalletMode::layer2d, believed, scene, truth, perception,
                                  seed * 1000003 + static_cast<std::uint64_t>(k));
        ++row.measurements;
        const cell::NextPick next = run.flow->next_pick();
        const auto* g = std::get_if<cell::Grasp>(&next);
        if (!g) {
          ++row.missed;
          continue;
        }
        const Iso3 T_pallet_grasp = believed.T_base_pallet.inverse() * g->T_base_tool;
        const double dp = (T_pallet_grasp.translation() - top_face_centre(b.box)).norm();
        const Vec3 tx = T_pallet_grasp.linear().col(0);
        const double dyaw = std::abs(rad2deg(std::remainder(std::atan2(tx.y(), tx.x()), kPi)));
        pos.add(dp);
        rot.add(dyaw);
        all_pos.add(dp);
        all_rot.add(dyaw);
      }
      row.position_mean_mm = pos.mean();
      row.position_std_mm = pos.std();
      row.orientation_mean_deg = rot.mean();
      row.orientation_std_deg = rot.std();
      e.rows.push_back(row);
    }
  e.position_mean_mm = all_pos.mean();
  e.orientation_mean_deg = all_rot.mean();
  e.calibration.trials = cal_rot.n;
  e.calibration.rotation_mean_deg = cal_rot.mean();
  e.calibration.rotation_max_deg = cal_rot.max;
  e.calibration.translation_mean_mm = cal_trans.mean();
  e.calibration.translation_max_mm = cal_trans.max;
  return e;
}

}  // namespace depal::sim
