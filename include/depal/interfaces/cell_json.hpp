#pragma once
// CELL.json: the cell's installation parameters (cell::CellConfig). Every field is optional; a
// missing one keeps the papers' set-up (CellConfig::paper_setup()). Poses are
// {"position_mm": [x, y, z], "quaternion_wxyz": [w, x, y, z]}; angles in files are degrees.
//   {"T_base_pallet", "T_flange_tool", "T_tool_sensor", "T_pallet_place": pose,
//    "pallet": {"size_mm": [L, W], "base_height_mm": H_p},
//    "layer_height_mm": L_h, "max_heap_height_mm": Hh_max, "box_size_mm": [L, W, H],
//    "corner_offset_mm", "review_moves": [pose, pose] (sensor frame, relative to the scan pose),
//    "sweep": {"height_mm", "step_mm", "speed_mm_s"},
//    "workspace": {"min_mm": [x, y, z], "max_mm": [x, y, z]} (base frame),
//    "robot": {"speed_mm_s", "accel_mm_s2", "rot_speed_deg_s", "rot_accel_deg_s2", "settle_s"},
//    "gripper": {"cup_size_mm", "vacuum_threshold_kpa", "max_vacuum_kpa", "grip_s", "release_s",
//                "touch_s"},
//    "approach_mm"}
// Unknown fields and bad values are InputErrors naming the file and the field.

#include <string>

#include "depal/cell/cell_config.hpp"

namespace depal::io {

cell::CellConfig parse_cell_json(const std::string& text, const std::string& name);
cell::CellConfig read_cell_json(const std::string& path);
std::string format_cell_json(const cell::CellConfig& config);

}  // namespace depal::io
