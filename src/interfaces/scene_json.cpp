#include "depal/interfaces/scene_json.hpp"

#include "depal/interfaces/error.hpp"
#include "depal/interfaces/json_fields.hpp"
#include "depal/interfaces/text.hpp"

namespace depal::io {

sim::Scene parse_scene_json(const std::string& text, const std::string& name) {
  const nlohmann::json doc = parse_json(text, name);
  const JsonReader root(doc, name, "");
  root.only({"pallet", "boxes"});
  sim::Scene scene;
  if (root.has("pallet")) {
    const JsonReader p = root.object("pallet");
    p.only({"size_mm", "base_height_mm"});
    scene.pallet.size_mm = p.vec2_or("size_mm", scene.pallet.size_mm);
    if (!(scene.pallet.size_mm.array() > 0.0).all()) p.fail("size_mm", "must be > 0");
    scene.pallet.base_height_mm = p.positive_or("base_height_mm", scene.pallet.base_height_mm);
  }
  if (!root.has("boxes")) return scene;
  const nlohmann::json& boxes = root.at("boxes");
  if (!boxes.is_array()) root.fail("boxes", "expected an array");
  for (size_t i = 0; i < boxes.size(); ++i) {
    const std::string where = "boxes[" + std::to_string(i) + "]";
    const JsonReader b(boxes[i], name, where);
    b.only({"size_mm", "position_mm", "quaternion_wxyz", "model"});
    sim::SceneBox sb;
    sb.box.size_mm = b.vec3("size_mm");
    if (!(sb.box.size_mm.array() > 0.0).all()) b.fail("size_mm", "must be > 0");
    nlohmann::json pose = nlohmann::json::object();
    pose["position_mm"] = b.at("position_mm");
    if (b.has("quaternion_wxyz")) pose["quaternion_wxyz"] = b.at("quaternion_wxyz");
    sb.box.T_world_box = pose_from_json(pose, name, where);
    if (b.has("model")) {
      if (!b.at("model").is_string()) b.fail("model", "expected a string");
      sb.model = b.at("model").get<std::string>();
    }
    scene.boxes.push_back(std::move(sb));
  }
  return scene;
}

sim::Scene read_scene_json(const std::string& path) {
  return parse_scene_json(read_file(path), path);
}

std::string format_scene_json(const sim::Scene& scene) {
  nlohmann::json boxes = nlohmann::json::array();
  for (const sim::SceneBox& sb : scene.boxes) {
    if (!sb.present) continue;
    nlohmann::json b = pose_to_json(sb.box.T_world_box);
    b["size_mm"] = vec_to_json(sb.box.size_mm);
    if (!sb.model.empty()) b["model"] = sb.model;
    boxes.push_back(std::move(b));
  }
  const nlohmann::json doc = {{"pallet",
                               {{"size_mm", {scene.pallet.size_mm.x(), scene.pallet.size_mm.y()}},
                                {"base_height_mm", scene.pallet.base_height_mm}}},
                              {"boxes", boxes}};
  return doc.dump(2) + "\n";
}

void write_scene_json(const std::string& path, const sim::Scene& scene) {
  write_file_atomic(path, format_scene_json(scene));
}

}  // namespace depal::io
