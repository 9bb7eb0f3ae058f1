#include "depal/interfaces/cell_json.hpp"

#include <stdexcept>

#include "depal/interfaces/error.hpp"
#include "depal/interfaces/json_fields.hpp"
#include "depal/interfaces/text.hpp"

namespace depal::io {

cell::CellConfig parse_cell_json(const std::string& text, const std::string& name) {
  const nlohmann::json doc = parse_json(text, name);
  const JsonReader r(doc, name, "");
  r.only({"T_base_pallet", "T_flange_tool", "T_tool_sensor", "T_pallet_place", "pallet",
          "layer_height_mm", "max_heap_height_mm", "box_size_mm", "corner_offset_mm",
          "review_moves", "sweep", "workspace", "robot", "gripper", "approach_mm"});
  cell::CellConfig c = cell::CellConfig::paper_setup();
  c.T_base_pallet = r.pose_or("T_base_pallet", c.T_base_pallet);
  c.T_flange_tool = r.pose_or("T_flange_tool", c.T_flange_tool);
  c.T_tool_sensor = r.pose_or("T_tool_sensor", c.T_tool_sensor);
  c.T_pallet_place = r.pose_or("T_pallet_place", c.T_pallet_place);
  if (r.has("pallet")) {
    const JsonReader p = r.object("pallet");
    p.only({"size_mm", "base_height_mm"});
    c.pallet_size_mm = p.vec2_or("size_mm", c.pallet_size_mm);
    c.base_height_mm = p.positive_or("base_height_mm", c.base_height_mm);
  }
  c.layer_height_mm = r.positive_or("layer_height_mm", c.layer_height_mm);
  c.max_heap_height_mm = r.positive_or("max_heap_height_mm", c.max_heap_height_mm);
  c.box_size_mm = r.vec3_or("box_size_mm", c.box_size_mm);
  c.corner_offset_mm = r.number_or("corner_offset_mm", c.corner_offset_mm);
  if (r.has("review_moves")) {
    const auto& moves = r.at("review_moves");
    if (!moves.is_array()) r.fail("review_moves", "expected an array of poses");
    c.review_moves.clear();
    for (size_t i = 0; i < moves.size(); ++i)
      c.review_moves.push_back(
          pose_from_json(moves[i], name, "review_moves[" + std::to_string(i) + "]"));
  }
  if (r.has("sweep")) {
    const JsonReader s = r.object("sweep");
    s.only({"height_mm", "step_mm", "speed_mm_s"});
    c.sweep_height_mm = s.positive_or("height_mm", c.sweep_height_mm);
    c.sweep_step_mm = s.positive_or("step_mm", c.sweep_step_mm);
    c.sweep_speed_mm_s = s.positive_or("speed_mm_s", c.sweep_speed_mm_s);
  }
  if (r.has("workspace")) {
    const JsonReader w = r.object("workspace");
    w.only({"min_mm", "max_mm"});
    c.workspace.min_mm = w.vec3_or("min_mm", c.workspace.min_mm);
    c.workspace.max_mm = w.vec3_or("max_mm", c.workspace.max_mm);
  }
  if (r.has("robot")) {
    const JsonReader m = r.object("robot");
    m.only({"speed_mm_s", "accel_mm_s2", "rot_speed_deg_s", "rot_accel_deg_s2", "settle_s"});
    c.motion.speed_mm_s = m.positive_or("speed_mm_s", c.motion.speed_mm_s);
    c.motion.accel_mm_s2 = m.positive_or("accel_mm_s2", c.motion.accel_mm_s2);
    c.motion.rot_speed_rad_s =
        deg2rad(m.positive_or("rot_speed_deg_s", rad2deg(c.motion.rot_speed_rad_s)));
    c.motion.rot_accel_rad_s2 =
        deg2rad(m.positive_or("rot_accel_deg_s2", rad2deg(c.motion.rot_accel_rad_s2)));
    c.motion.settle_s = m.number_or("settle_s", c.motion.settle_s);
  }
  if (r.has("gripper")) {
    const JsonReader g = r.object("gripper");
    g.only({"cup_size_mm", "vacuum_threshold_kpa", "max_vacuum_kpa", "grip_s", "release_s",
            "touch_s"});
    c.gripper.cup_size_mm = g.positive_or("cup_size_mm", c.gripper.cup_size_mm);
    c.gripper.vacuum_threshold_kpa =
        g.positive_or("vacuum_threshold_kpa", c.gripper.vacuum_threshold_kpa);
    c.gripper.max_vacuum_kpa = g.positive_or("max_vacuum_kpa", c.gripper.max_vacuum_kpa);
    c.gripper.grip_s = g.number_or("grip_s", c.gripper.grip_s);
    c.gripper.release_s = g.number_or("release_s", c.gripper.release_s);
    c.gripper.touch_s = g.number_or("touch_s", c.gripper.touch_s);
  }
  c.approach_mm = r.number_or("approach_mm", c.approach_mm);
  try {
    c.validate();
  } catch (const std::invalid_argument& e) {
    throw InputError(name, 0, e.what());
  }
  return c;
}

cell::CellConfig read_cell_json(const std::string& path) {
  return parse_cell_json(read_file(path), path);
}

std::string format_cell_json(const cell::CellConfig& c) {
  nlohmann::json moves = nlohmann::json::array();
  for (const Iso3& m : c.review_moves) moves.push_back(pose_to_json(m));
  const nlohmann::json doc = {
      {"T_base_pallet", pose_to_json(c.T_base_pallet)},
      {"T_flange_tool", pose_to_json(c.T_flange_tool)},
      {"T_tool_sensor", pose_to_json(c.T_tool_sensor)},
      {"T_pallet_place", pose_to_json(c.T_pallet_place)},
      {"pallet",
       {{"size_mm", {c.pallet_size_mm.x(), c.pallet_size_mm.y()}},
        {"base_height_mm", c.base_height_mm}}},
      {"layer_height_mm", c.layer_height_mm},
      {"max_heap_height_mm", c.max_heap_height_mm},
      {"box_size_mm", vec_to_json(c.box_size_mm)},
      {"corner_offset_mm", c.corner_offset_mm},
      {"review_moves", moves},
      {"sweep",
       {{"height_mm", c.sweep_height_mm},
        {"step_mm", c.sweep_step_mm},
        {"speed_mm_s", c.sweep_speed_mm_s}}},
      {"workspace",
       {{"min_mm", vec_to_json(c.workspace.min_mm)}, {"max_mm", vec_to_json(c.workspace.max_mm)}}},
      {"robot",
       {{"speed_mm_s", c.motion.speed_mm_s},
        {"accel_mm_s2", c.motion.accel_mm_s2},
        {"rot_speed_deg_s", rad2deg(c.motion.rot_speed_rad_s)},
        {"rot_accel_deg_s2", rad2deg(c.motion.rot_accel_rad_s2)},
        {"settle_s", c.motion.settle_s}}},
      {"gripper",
       {{"cup_size_mm", c.gripper.cup_size_mm},
        {"vacuum_threshold_kpa", c.gripper.vacuum_threshold_kpa},
        {"max_vacuum_kpa", c.gripper.max_vacuum_kpa},
        {"grip_s", c.gripper.grip_s},
        {"release_s", c.gripper.release_s},
        {"touch_s", c.gripper.touch_s}}},
      {"approach_mm", c.approach_mm}};
  return doc.dump(2) + "\n";
}

}  // namespace depal::io
