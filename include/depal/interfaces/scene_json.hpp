#pragma once
// SCENE.json, a simulated pallet in the pallet frame (origin at the centre of the pallet's top
// surface, z up, x along the length L), mm:
//   {"pallet": {"size_mm": [L, W], "base_height_mm": H},
//    "boxes": [{"size_mm": [l, w, h], "position_mm": [x, y, z] (box centre),
//               "quaternion_wxyz": [w, x, y, z], "model": "name" (optional)}]}
// Every bad input is an InputError naming the file and the field (e.g. boxes[3].size_mm).

#include <string>

#include "depal/sim/scene.hpp"

namespace depal::io {

sim::Scene parse_scene_json(const std::string& text, const std::string& name);
sim::Scene read_scene_json(const std::string& path);

/// Present boxes only (picked boxes are not part of a pallet description).
std::string format_scene_json(const sim::Scene& scene);
void write_scene_json(const std::string& path, const sim::Scene& scene);

}  // namespace depal::io
