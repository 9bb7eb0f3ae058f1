#pragma once
// The robot cell's installation parameters (paper 001, sections 2.1 and 3): frames, pallet and
// layer geometry, the predefined re-view moves, the reachable workspace, robot and gripper limits.
// Defaults reproduce the papers' set-up (KUKA KR 15/2, LMS200 on a square vacuum gripper, a
// 1100 x 600 mm pallet with H_p = 1000 mm, 350 x 250 x 150 mm boxes, L_h = 150 mm).

#include <string>
#include <vector>

#include "depal/geometry/types.hpp"

namespace depal::cell {

/// Axis-aligned box in the robot base frame (mm) that the tool (TCP) must stay in.
struct Workspace {
  Vec3 min_mm{300.0, -1100.0, -400.0};
  Vec3 max_mm{2100.0, 1100.0, 1900.0};
  bool contains(const Vec3& p_base) const {
    return (p_base.array() >= min_mm.array()).all() && (p_base.array() <= max_mm.array()).all();
  }
};

/// Cartesian linear motion limits of the tool (the paper: linear moves at maximum speed).
struct MotionLimits {
  double speed_mm_s = 2000.0;  ///< KR 15/2 linear TCP speed
  double accel_mm_s2 = 6000.0;
  double rot_speed_rad_s = deg2rad(180.0);
  double rot_accel_rad_s2 = deg2rad(540.0);
  double settle_s = 0.05;  ///< added to every move (controller overhead, exact stop)
};

struct GripperConfig {
  double cup_size_mm = 100.0;          ///< side of the square suction cup
  double vacuum_threshold_kpa = 40.0;  ///< reading (kPa below ambient) that counts as sealed
  double max_vacuum_kpa = 70.0;        ///< reading with the cup fully on a face
  double grip_s = 0.3;                 ///< vacuum build-up before a lift
  double release_s = 0.2;
  double touch_s = 0.15;  ///< dwell for the orientation-test reading
};

/// Construct with CellConfig::paper_setup(): the frames below need it (plain construction leaves
/// them identity).
struct CellConfig {
  // Frames (p_a = T_a_b * p_b).
  Iso3 T_base_pallet = Iso3::Identity();  ///< pallet frame (top-surface centre) in the base frame
  Iso3 T_flange_tool = Iso3::Identity();  ///< tool (TCP, suction-cup face, z out of the cup)
  Iso3 T_tool_sensor = Iso3::Identity();  ///< calibrated sensor mount
  // Pallet and layers (paper 001 section 2.1).
  Vec2 pallet_size_mm{1100.0, 600.0};     ///< top surface, x along the length
  double base_height_mm = 1000.0;         ///< H_p: pallet top above the ground
  double layer_height_mm = 150.0;         ///< L_h
  double max_heap_height_mm = 750.0;      ///< Hh_max: highest heap above the pallet top
  Vec3 box_size_mm{350.0, 250.0, 150.0};  ///< layer2d: the identical boxes, L >= W, H = L_h
  // Layer scan pose: sensor this far (horizontally) off the pallet corner (-x, -y), looking along
  // the corner's bisector so that y_s makes 45 deg with the pallet sides.
  double corner_offset_mm = 300.0;
  /// The two predefined re-view moves, applied to the scan pose in the sensor frame
  /// (T_pallet_sensor_review = T_pallet_sensor_scan * move).
  std::vector<Iso3> review_moves;
  // 3D sweep (paper 000): the sensor moves along x over the pallet centre, this high above the
  // pallet top, with a scan line every sweep_step_mm.
  double sweep_height_mm = 1200.0;
  double sweep_step_mm = 10.0;
  double sweep_speed_mm_s = 400.0;
  // Motion and handling.
  Workspace workspace;
  MotionLimits motion;
  GripperConfig gripper;
  double approach_mm = 100.0;              ///< straight approach/retreat distance above a grasp
  Iso3 T_pallet_place = Iso3::Identity();  ///< tool pose where boxes are released (pallet frame)

  /// The papers' set-up (the defaults of every field; see cell_config.cpp).
  static CellConfig paper_setup();
  /// Throws std::invalid_argument naming the first bad field.
  void validate() const;
};

}  // namespace depal::cell
