#include "depal/cell/cell_config.hpp"

#include <stdexcept>

#include "depal/geometry/pose.hpp"

namespace depal::cell {

CellConfig CellConfig::paper_setup() {
  CellConfig c;
  // Robot base on the floor 1200 mm from the pallet centre; pallet top 1000 mm above the floor.
  c.T_base_pallet.translation() = Vec3(1200.0, 0.0, 1000.0 - 450.0);
  c.T_flange_tool.translation() = Vec3(0.0, 0.0, 250.0);
  // Sensor on the gripper body: 150 mm beside the cup axis, 100 mm above the cup face, turned
  // 180 deg about x so that z_s points up while the tool z points down.
  c.T_tool_sensor = make_pose(Vec3(0.0, 150.0, -100.0), Quat(0.0, 1.0, 0.0, 0.0));
  // Re-view moves (figure 4b), relative to the scan pose off the (-x, -y) corner of the 1100 x 600
  // pallet. From one corner, faces turned 20-70 deg within the layer meet the beams at grazing
  // incidence, where the detector refuses them; so the moves look from elsewhere: 300 mm off the
  // (+x, -y) corner along its bisector, then 300 mm off the middle of the -y side along +y
  // (measured on 100 pallets: 77 cleared, against 53 with small moves beside the scan pose).
  const Iso3 T_scan =
      make_pose(Vec3(-762.13, -512.13, 0.0), Quat(Eigen::AngleAxisd(deg2rad(45.0), Vec3::UnitZ())));
  const auto view_from = [&](const Vec2& xy, double yaw_deg) {
    return Iso3(T_scan.inverse() *
                make_pose(Vec3(xy.x(), xy.y(), 0.0),
                          Quat(Eigen::AngleAxisd(deg2rad(yaw_deg), Vec3::UnitZ()))));
  };
  c.review_moves = {view_from(Vec2(762.13, -512.13), 135.0), view_from(Vec2(0.0, -600.0), 90.0)};
  // Place boxes beside the pallet (a conveyor), tool pointing down.
  c.T_pallet_place = make_pose(Vec3(0.0, 700.0, 300.0), Quat(0.0, 1.0, 0.0, 0.0));
  return c;
}

void CellConfig::validate() const {
  const auto bad = [](const std::string& what) { throw std::invalid_argument("cell: " + what); };
  if (!(pallet_size_mm.array() > 0.0).all()) bad("pallet size_mm must be > 0");
  if (!(base_height_mm > 0.0)) bad("base_height_mm must be > 0");
  if (!(layer_height_mm > 0.0)) bad("layer_height_mm must be > 0");
  if (!(max_heap_height_mm >= layer_height_mm))
    bad("max_heap_height_mm must be >= layer_height_mm");
  if (!(box_size_mm.array() > 0.0).all()) bad("box_size_mm must be > 0");
  if (box_size_mm.x() < box_size_mm.y()) bad("box_size_mm must list L >= W");
  if (!(corner_offset_mm >= 0.0)) bad("corner_offset_mm must be >= 0");
  if (!(sweep_step_mm > 0.0) || !(sweep_speed_mm_s > 0.0)) bad("sweep step and speed must be > 0");
  if (!(workspace.min_mm.array() < workspace.max_mm.array()).all())
    bad("workspace min must be < max");
  if (!(motion.speed_mm_s > 0.0 && motion.accel_mm_s2 > 0.0 && motion.rot_speed_rad_s > 0.0 &&
        motion.rot_accel_rad_s2 > 0.0 && motion.settle_s >= 0.0))
    bad("robot speeds and accelerations must be > 0");
  if (!(gripper.cup_size_mm > 0.0)) bad("gripper cup_size_mm must be > 0");
  if (!(gripper.vacuum_threshold_kpa > 0.0 &&
        gripper.vacuum_threshold_kpa < gripper.max_vacuum_kpa))
    bad("gripper vacuum_threshold_kpa must be in (0, max_vacuum_kpa)");
  if (!(approach_mm >= 0.0)) bad("approach_mm must be >= 0");
}

}  // namespace depal::cell
