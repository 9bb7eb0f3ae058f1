#include "depal/sim/eval3d.hpp"

#include <cmath>
#include <cstdio>

#include "depal/geometry/pose.hpp"

namespace depal::sim {

namespace {

// The rotations that map a cuboid with distinct sizes onto itself.
const std::array<Mat3, 4>& symmetries() {
  static const std::array<Mat3, 4> s = [] {
    std::array<Mat3, 4> r;
    r[0] = Mat3::Identity();
    r[1] = Vec3(1, -1, -1).asDiagonal();
    r[2] = Vec3(-1, 1, -1).asDiagonal();
    r[3] = Vec3(-1, -1, 1).asDiagonal();
    return r;
  }();
  return s;
}

}  // namespace

DetectionError detection_error(const algo::DetectedBox& detected, const BoxTruth& truth) {
  DetectionError e;
  e.centre_mm = (detected.box.centre() - truth.box.centre()).norm();
  const Mat3 Rd = detected.box.T_world_box.linear();
  const Mat3 Rt = truth.box.T_world_box.linear();
  e.rotation_deg = 180.0;
  for (const Mat3& S : symmetries())
    e.rotation_deg = std::min(e.rotation_deg, rad2deg(rotation_angle_between(Rd * S, Rt)));
  e.grasp_position_mm = (detected.grasp_position - truth.grasp_position_world).norm();
  e.grasp_normal_deg = rad2deg(
      std::acos(std::clamp(detected.grasp_normal.dot(truth.grasp_normal_world), -1.0, 1.0)));
  // Yaw: the angle between the truth's first in-plane grasp-face axis and the nearest detected
  // in-plane axis direction (a rectangle maps onto itself by half turns).
  const algo::FaceFrame ft = algo::face_frame(truth.box, truth.grasp_face);
  const algo::FaceFrame fd = algo::face_frame(detected.box, detected.grasp_face);
  const Vec3 n = ft.normal;
  auto flat = [&](const Vec3& v) { return Vec3(v - v.dot(n) * n).normalized(); };
  const Vec3 ut = flat(ft.u);
  double best = 180.0;
  for (const Vec3& cand : {fd.u, fd.v}) {
    const double c = std::abs(flat(cand).dot(ut));
    best = std::min(best, rad2deg(std::acos(std::clamp(c, -1.0, 1.0))));
  }
  e.yaw_deg = best;
  return e;
}

ScenarioScore score_detections(const Scenario3d& scenario, const algo::Detect3dResult& result,
                               const algo::ModelDatabase& db, const MatchConfig& config) {
  ScenarioScore s;
  s.truth_boxes = static_cast<int>(scenario.truth.size());
  std::vector<int> matched(scenario.truth.size(), -1);
  for (size_t d = 0; d < result.boxes.size(); ++d) {
    const algo::DetectedBox& det = result.boxes[d];
    ++s.reported;
    const std::string& name = db.models[static_cast<size_t>(det.model)].model.name;
    int best = -1;
    DetectionError best_err;
    for (size_t t = 0; t < scenario.truth.size(); ++t) {
      const BoxTruth& tr = scenario.truth[t];
      if (tr.model != name) continue;
      const DetectionError e = detection_error(det, tr);
      if (e.centre_mm <= config.max_centre_error_mm &&
          e.rotation_deg <= config.max_rotation_error_deg &&
          (best < 0 || e.centre_mm < best_err.centre_mm))
        best = static_cast<int>(t), best_err = e;
    }
    if (best >= 0 && matched[static_cast<size_t>(best)] < 0) {
      matched[static_cast<size_t>(best)] = static_cast<int>(d);
      ++s.correct;
      s.errors.push_back(best_err);
    } else {
      ++s.false_boxes;
      char buf[300];
      const algo::FaceFrame ff = algo::face_frame(det.box, det.grasp_face);
      std::snprintf(buf, sizeof buf,
                    "%s at (%.0f, %.0f, %.0f) mm, grasp face %.0f x %.0f at z %.0f, sides %.2f, "
                    "coverage %.2f%s",
                    name.c_str(), det.box.centre().x(), det.box.centre().y(), det.box.centre().z(),
                    2 * ff.half.x(), 2 * ff.half.y(), ff.centre.z(), det.min_side_support,
                    det.coverage, best >= 0 ? " (duplicate)" : "");
      s.false_descriptions.emplace_back(buf);
    }
    if (det.graspable) {
      const bool ok = best >= 0 && scenario.truth[static_cast<size_t>(best)].free();
      if (!ok) ++s.graspable_wrong;
    }
  }
  for (size_t t = 0; t < scenario.truth.size(); ++t) {
    const BoxTruth& tr = scenario.truth[t];
    if (!tr.free() || tr.grasp_visible_fraction() < config.min_grasp_visible) continue;
    ++s.eligible;
    if (matched[t] >= 0) ++s.eligible_detected;
  }
  return s;
}

algo::Detect3dConfig detection_config_for(const Scenario3d& scenario) {
  if (scenario.sensor_kind == SensorKind::camera) {
    algo::Detect3dConfig c = algo::Detect3dConfig::camera();
    c.rays_cloud = algo::SensorRays::central(scenario.T_world_sensor.front().translation());
    return c;
  }
  algo::Detect3dConfig c = algo::Detect3dConfig::sweep();
  const Vec3 first = scenario.T_world_sensor.front().translation();
  const Vec3 last = scenario.T_world_sensor.back().translation();
  if ((last - first).norm() > 1e-6) c.rays_cloud = algo::SensorRays::swept(first, last - first);
  return c;
}

std::vector<Eval3dRow> run_eval3d(const Eval3dConfig& config) {
  const algo::ModelDatabase db = algo::build_model_database(config.scenario.scene.models);
  std::vector<Eval3dRow> rows;
  for (SceneKind scene : config.scenes) {
    for (SensorKind sensor : config.sensors) {
      Eval3dRow row;
      row.scene = scene;
      row.sensor = sensor;
      for (int i = 0; i < config.count; ++i) {
        const Scenario3d s = simulate_scenario(
            scene, sensor, config.seed + static_cast<std::uint64_t>(i), config.scenario);
        const algo::Detect3dResult r = algo::detect_boxes(s.cloud, db, detection_config_for(s));
        const ScenarioScore sc = score_detections(s, r, db, config.match);
        ++row.scenarios;
        row.detect_ms.push_back(r.timing.total);
        ScenarioScore& t = row.total;
        t.truth_boxes += sc.truth_boxes;
        t.eligible += sc.eligible;
        t.eligible_detected += sc.eligible_detected;
        t.reported += sc.reported;
        t.correct += sc.correct;
        t.false_boxes += sc.false_boxes;
        t.graspable_wrong += sc.graspable_wrong;
        t.errors.insert(t.errors.end(), sc.errors.begin(), sc.errors.end());
        for (const std::string& f : sc.false_descriptions)
          t.false_descriptions.push_back("seed " + std::to_string(s.seed) + ": " + f);
      }
      rows.push_back(std::move(row));
    }
  }
  return rows;
}

}  // namespace depal::sim
