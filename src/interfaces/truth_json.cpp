#include "depal/interfaces/truth_json.hpp"

#include <algorithm>
#include <cmath>

#include "depal/interfaces/json_fields.hpp"

namespace depal::io {

namespace {

/// Angle (deg) between world up and the box axis nearest to it: 0 for a box lying flat on a face.
double tilt_deg(const OrientedBox& box) {
  const double up = box.T_world_box.linear().row(2).cwiseAbs().maxCoeff();
  return rad2deg(std::acos(std::clamp(up, -1.0, 1.0)));
}

nlohmann::json box_json(const sim::BoxTruth& t) {
  nlohmann::json visible = nlohmann::json::object();
  for (size_t f = 0; f < 6; ++f) visible[sim::kFaceNames[f]] = t.visible_fraction[f];
  nlohmann::json j = pose_to_json(t.box.T_world_box);
  j["index"] = t.index;
  j["label"] = t.index + 1;
  j["model"] = t.model;
  j["size_mm"] = vec_to_json(t.box.size_mm);
  j["tilt_deg"] = tilt_deg(t.box);
  j["on_top"] = t.on_top;
  j["free"] = t.free();
  j["visible_fraction"] = visible;
  j["grasp"] = {{"face", sim::kFaceNames[static_cast<size_t>(t.grasp_face)]},
                {"position_mm", vec_to_json(t.grasp_position_world)},
                {"normal", vec_to_json(t.grasp_normal_world)},
                {"visible_fraction", t.grasp_visible_fraction()}};
  return j;
}

}  // namespace

nlohmann::json scenario_truth_json(const sim::Scenario3d& s, const std::string& cloud_file) {
  nlohmann::json poses = nlohmann::json::array();
  for (const Iso3& T : s.T_world_sensor) poses.push_back(pose_to_json(T));
  nlohmann::json boxes = nlohmann::json::array();
  for (const sim::BoxTruth& t : s.truth) boxes.push_back(box_json(t));
  nlohmann::json j = {{"file", cloud_file},
                      {"scene", sim::to_string(s.scene_kind)},
                      {"sensor", sim::to_string(s.sensor_kind)},
                      {"seed", s.seed},
                      {"width", s.cloud.width},
                      {"height", s.cloud.height},
                      {"pallet",
                       {{"size_mm", {s.scene.pallet.size_mm.x(), s.scene.pallet.size_mm.y()}},
                        {"base_height_mm", s.scene.pallet.base_height_mm}}},
                      {"sensor_poses", std::move(poses)},
                      {"boxes", std::move(boxes)}};
  if (s.intrinsics) {
    const sim::CameraIntrinsics& k = *s.intrinsics;
    j["camera"] = {{"width", k.width}, {"height", k.height}, {"fx", k.fx},
                   {"fy", k.fy},       {"cx", k.cx},         {"cy", k.cy}};
  }
  return j;
}

std::string format_truth_json(const std::vector<nlohmann::json>& entries) {
  const nlohmann::json doc = {
      {"frame", "world: origin at the centre of the pallet top, z up, x along the pallet length"},
      {"units", {{"length", "mm"}, {"angle", "deg"}}},
      {"clouds", entries}};
  return doc.dump(2) + "\n";
}

}  // namespace depal::io
