#include "depal/sim/eval3d.hpp"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdio>
#include <string>

#include "depal/geometry/pose.hpp"

namespace depal::sim {

namespace {

// The rotations that map a cuboid of this size onto itself: the signed axis permutations (det +1)
// that swap only axes of equal length (0.5 mm). Four half turns for distinct sizes; eight for a
// square face; 24 for a cube.
std::vector<Mat3> symmetries(const Vec3& size_mm) {
  std::vector<Mat3> out;
  std::array<int, 3> perm{0, 1, 2};
  do {
    bool equal_lengths = true;
    for (int i = 0; i < 3; ++i)
      equal_lengths = equal_lengths && std::abs(size_mm[perm[i]] - size_mm[i]) <= 0.5;
    if (!equal_lengths) continue;
    for (int signs = 0; signs < 8; ++signs) {
      Mat3 S = Mat3::Zero();
      for (int i = 0; i < 3; ++i) S(perm[i], i) = (signs >> i) & 1 ? -1.0 : 1.0;
      if (S.determinant() > 0.0) out.push_back(S);
    }
  } while (std::next_permutation(perm.begin(), perm.end()));
  return out;
}

bool same_model(const algo::ModelDatabase& db, int model, const BoxTruth& truth) {
  return db.models[static_cast<size_t>(model)].model.name == truth.model;
}

// The box in the detection frame.
OrientedBox to_detection(const OrientedBox& b, const algo::Detect3dResult& r) {
  OrientedBox out = b;
  out.T_world_box = r.T_detect_cloud * b.T_world_box;
  return out;
}

// Grasp-face sides of the truth box that have an edge line running along them (bit per side,
// sides in corner order c0-c1, c1-c2, c2-c3, c3-c0).
int sides_with_lines(const std::array<Vec3, 4>& corners, const algo::Detect3dResult& r,
                     const MatchConfig& config) {
  int mask = 0;
  const double cos_min = std::cos(deg2rad(config.side_angle_deg));
  for (int sd = 0; sd < 4; ++sd) {
    const Vec3 a = corners[static_cast<size_t>(sd)], b = corners[static_cast<size_t>((sd + 1) % 4)];
    const Vec3 d = (b - a).normalized();
    const Line3 side{a, d, 0.0};
    for (const algo::EdgeLine& l : r.lines) {
      if (std::abs(l.line.direction.dot(d)) < cos_min) continue;
      if (side.distance(l.start) > config.side_distance_mm ||
          side.distance(l.end) > config.side_distance_mm)
        continue;
      // The line must overlap the side.
      const double s0 = d.dot(l.start - a), s1 = d.dot(l.end - a);
      const double len = (b - a).norm();
      if (std::min(std::max(s0, s1), len) - std::max(std::min(s0, s1), 0.0) > 0.25 * len) {
        mask |= 1 << sd;
        break;
      }
    }
  }
  return mask;
}

// A correct detection and its errors, one line.
std::string describe_match(const algo::DetectedBox& det, const algo::BoxRefinement* ref,
                           const BoxTruth& tr, const DetectionError& e) {
  const double tilt = rad2deg(std::acos(std::clamp(tr.grasp_normal_world.z(), -1.0, 1.0)));
  // The grasp position error (world: x along the default sweep) and the true in-plane direction
  // of the grasp face's first axis (deg from world x, mod 180).
  const Vec3 dp = det.grasp_position - tr.grasp_position_world;
  const Vec3 u = algo::face_frame(tr.box, tr.grasp_face).u;
  const double true_yaw = rad2deg(std::atan2(u.y(), u.x()));
  char buf[800];
  std::snprintf(buf, sizeof buf,
                "pos %.2f mm (%+.2f, %+.2f, %+.2f), normal %.2f deg, yaw %.2f deg: %s at (%.0f, "
                "%.0f, %.0f), yaw %.1f deg, tilt %.1f deg, grasp face %.0f %% seen; from %s, %s, "
                "sides %.2f, coverage %.2f, plane rms %.1f mm",
                e.grasp_position_mm, dp.x(), dp.y(), dp.z(), e.grasp_normal_deg, e.yaw_deg,
                tr.model.c_str(), tr.box.centre().x(), tr.box.centre().y(), tr.box.centre().z(),
                true_yaw, tilt, 100.0 * tr.grasp_visible_fraction(),
                det.vertex >= 0 ? "vertex" : "face region",
                det.kind == algo::BoxKind::kBox ? "box" : "surface", det.min_side_support,
                det.coverage, det.plane_rms_mm);
  std::string out = buf;
  if (ref) {
    const auto& o = ref->outside_samples;
    std::snprintf(buf, sizeof buf,
                  "; refined %s%s%s (plane %d points, rms %.1f mm; outside samples %d %d %d %d, "
                  "shift %.2f mm, yaw %.2f deg [%.2f, %.2f], normal %.2f deg, violations %d -> %d; "
                  "side planes %d %d %d %d%s%s)",
                  ref->applied ? (ref->in_plane ? "pose" : "plane") : "no",
                  ref->reason.empty() ? "" : ": ", ref->reason.c_str(), ref->plane_points,
                  ref->plane_rms_mm, o[0], o[1], o[2], o[3], ref->shift_mm,
                  rad2deg(ref->yaw_change_rad), rad2deg(ref->yaw_min_rad),
                  rad2deg(ref->yaw_max_rad), rad2deg(ref->normal_change_rad),
                  ref->violations_before, ref->violations_after, ref->side_points[0],
                  ref->side_points[1], ref->side_points[2], ref->side_points[3],
                  ref->side_planes_applied ? " applied" : ": ", ref->side_planes_reason.c_str());
    out += buf;
  }
  return out;
}

}  // namespace

double box_rotation_error_deg(const Mat3& R_a, const Mat3& R_b, const Vec3& size_mm) {
  double best = 180.0;
  for (const Mat3& S : symmetries(size_mm))
    best = std::min(best, rad2deg(rotation_angle_between(R_a * S, R_b)));
  return best;
}

std::string miss_reason(const BoxTruth& truth, const algo::Detect3dResult& result,
                        const algo::ModelDatabase& db, const MatchConfig& config,
                        std::string* detail) {
  const OrientedBox t = to_detection(truth.box, result);
  const algo::FaceFrame ff = algo::face_frame(t, algo::grasp_face_of(t));
  const std::array<Vec3, 4> corners{ff.centre - ff.half.x() * ff.u - ff.half.y() * ff.v,
                                    ff.centre + ff.half.x() * ff.u - ff.half.y() * ff.v,
                                    ff.centre + ff.half.x() * ff.u + ff.half.y() * ff.v,
                                    ff.centre - ff.half.x() * ff.u + ff.half.y() * ff.v};
  char buf[400];
  auto say = [&](const std::string& reason) {
    if (detail) *detail = reason + ": " + buf;
    return reason;
  };
  std::snprintf(buf, sizeof buf, "%s at (%.0f, %.0f, %.0f), grasp face %.0f %% seen",
                truth.model.c_str(), truth.box.centre().x(), truth.box.centre().y(),
                truth.box.centre().z(), 100.0 * truth.grasp_visible_fraction());
  const std::string what = buf;
  // The hypotheses of this box (from a vertex or a face region) that got furthest.
  const algo::HypothesisRecord* best = nullptr;
  auto progress = [](const algo::HypothesisRecord& h) {
    return h.stage * 100 + (h.rejection ? static_cast<int>(*h.rejection) : 99);
  };
  for (const algo::HypothesisRecord& h : result.recognition.trace) {
    if (!same_model(db, h.model, truth)) continue;
    bool near = false;
    for (const OrientedBox* b : {&h.hypothesis, &h.box})
      near = near || ((b->centre() - t.centre()).norm() <= config.hypothesis_centre_mm &&
                      box_rotation_error_deg(b->T_world_box.linear(), t.T_world_box.linear(),
                                             t.size_mm) <= config.hypothesis_rotation_deg);
    if (near && (!best || progress(h) > progress(*best))) best = &h;
  }
  if (!best) {
    int vertices = 0;
    for (const algo::SceneVertex& v : result.vertices)
      for (const Vec3& c : corners)
        if ((v.position - c).norm() <= config.corner_distance_mm) {
          ++vertices;
          break;
        }
    if (vertices == 0) {
      const int mask = sides_with_lines(corners, result, config);
      const bool adjacent = (mask & (mask >> 1)) != 0 || ((mask & 1) && (mask & 8));
      std::snprintf(buf, sizeof buf, "%s; sides with a line: %d", what.c_str(),
                    std::popcount(static_cast<unsigned>(mask)));
      return say(adjacent ? "no_vertex" : "no_edge_lines");
    }
    std::snprintf(buf, sizeof buf, "%s; %d vertices at its corners%s", what.c_str(), vertices,
                  result.recognition.budget_exhausted ? "; test budget exhausted" : "");
    return say("no_hypothesis");
  }
  const auto& s = best->side_support;
  std::snprintf(buf, sizeof buf,
                "%s; stage %d, coverage %.2f, through %.3f, plane rms %.1f mm, sides %.2f %.2f "
                "%.2f %.2f",
                what.c_str(), best->stage, best->coverage, best->contradiction_fraction,
                best->plane_rms_mm, s[0], s[1], s[2], s[3]);
  if (!best->rejection) return say("verified_off_pose");
  return say(std::string("rejected_") + algo::to_string(*best->rejection));
}

DetectionError detection_error(const algo::DetectedBox& detected, const BoxTruth& truth) {
  DetectionError e;
  e.centre_mm = (detected.box.centre() - truth.box.centre()).norm();
  const Mat3 Rd = detected.box.T_world_box.linear();
  const Mat3 Rt = truth.box.T_world_box.linear();
  e.rotation_deg = box_rotation_error_deg(Rd, Rt, truth.box.size_mm);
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
      s.error_descriptions.push_back(
          describe_match(det, d < result.refinements.size() ? &result.refinements[d] : nullptr,
                         scenario.truth[static_cast<size_t>(best)], best_err));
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
    if (matched[t] >= 0) {
      ++s.eligible_detected;
      continue;
    }
    std::string detail;
    ++s.misses[miss_reason(tr, result, db, config, &detail)];
    s.miss_descriptions.push_back(detail);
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
  auto detection_config = [&](const Scenario3d& s) {
    algo::Detect3dConfig c = detection_config_for(s);
    c.refine = c.refine && config.refine;
    c.recognition.trace_evidence = true;  // the miss descriptions print the refused tests' evidence
    return c;
  };
  std::vector<Eval3dRow> rows;
  for (SceneKind scene : config.scenes) {
    for (SensorKind sensor : config.sensors) {
      Eval3dRow row;
      row.scene = scene;
      row.sensor = sensor;
      for (int i = 0; i < config.count; ++i) {
        const Scenario3d s = simulate_scenario(
            scene, sensor, config.seed + static_cast<std::uint64_t>(i), config.scenario);
        const algo::Detect3dResult r = algo::detect_boxes(s.cloud, db, detection_config(s));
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
        for (const std::string& e : sc.error_descriptions)
          t.error_descriptions.push_back("seed " + std::to_string(s.seed) + ": " + e);
        for (const std::string& f : sc.false_descriptions)
          t.false_descriptions.push_back("seed " + std::to_string(s.seed) + ": " + f);
        for (const auto& [reason, n] : sc.misses) t.misses[reason] += n;
        for (const std::string& m : sc.miss_descriptions)
          t.miss_descriptions.push_back("seed " + std::to_string(s.seed) + ": " + m);
      }
      rows.push_back(std::move(row));
    }
  }
  return rows;
}

}  // namespace depal::sim
