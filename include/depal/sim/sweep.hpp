#pragma once
// Linear sweep of a downward-looking LMS line scanner over the pallet (paper 000, section 2.1):
// the scan plane is perpendicular to the motion, each scan line becomes one row of an organized
// 2.5D range image (column = beam), points in the world (pallet) frame.

#include <optional>
#include <span>
#include <vector>

#include "depal/geometry/scan.hpp"
#include "depal/sim/lms_scanner.hpp"
#include "depal/sim/scene.hpp"

namespace depal::sim {

struct SweepConfig {
  /// The scanner: 0.25 deg over 100 deg (401 beams), 1 mm resolution, 5 mm random error,
  /// mixed pixels from a 5-ray footprint (see LmsConfig). Its seed drives the noise.
  LmsConfig lms = default_lms();
  Vec3 start_world{-750.0, 0.0, 1500.0};  ///< sensor origin at the first scan line (world, mm)
  /// Motion direction (world; normalised on use; must not be vertical). Default: along the
  /// pallet length, from one short side's midpoint to the other's, 1.5 m above the pallet top.
  Vec3 direction_world = Vec3::UnitX();
  double length_mm = 1500.0;      ///< travel from the first to the last scan line
  double line_spacing_mm = 10.0;  ///< distance between scan lines along the motion
  /// Noise-free ranges of each beam's central ray (LmsScanner::scan_ideal): for tests.
  bool ideal = false;

  /// The LMS settings above (the LMS200 in mm mode with 0.25 deg steps).
  static LmsConfig default_lms();
  /// Scan lines in the sweep: floor(length / spacing) + 1 (151 by default).
  int line_count() const;
  /// Throws std::invalid_argument naming the first bad field (including the LMS config).
  void validate() const;
};

struct SweepScan {
  /// height = line_count() rows (scan lines in motion order), width = beam_count columns (beams
  /// in increasing angle: column 0 looks toward world -y for the default motion along +x).
  /// Points in the world frame, mm; no return = NaN. label = 1 + index of the box hit by the
  /// beam's central ray, 0 for the pallet, the ground or no hit.
  OrganizedCloud cloud;
  std::vector<Iso3> T_world_sensor;  ///< sensor pose of each row (x = beam at 0 deg, z = motion)
};

class SweepSensor {
 public:
  explicit SweepSensor(SweepConfig config);

  const SweepConfig& config() const { return config_; }
  /// Sensor pose of scan line `row` (0 <= row < line_count()).
  Iso3 sensor_pose(int row) const;
  /// The whole sweep. Deterministic: every call with the same config and scene gives the same
  /// cloud (the noise sequence restarts from config.lms.seed).
  SweepScan scan(const Scene& scene) const;
  /// A sweep along any sequence of sensor poses (e.g. the robot's measured flange poses times
  /// the hand-eye transform): one row per pose, same sensor model and determinism as scan().
  SweepScan scan(const Scene& scene, std::span<const Iso3> T_world_sensor_rows) const;
  /// The sensor origin (world) of the scan line nearest to p_world when p_world lies inside the
  /// swept volume (along the motion within half a line spacing of the first/last line, inside the
  /// field of view and the range limits); nullopt otherwise. Line of sight is not checked.
  std::optional<Vec3> viewpoint(const Vec3& p_world) const;

 private:
  SweepConfig config_;
  Mat3 R_world_sensor_;
  Vec3 direction_;
};

}  // namespace depal::sim
