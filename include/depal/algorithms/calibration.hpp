#pragma once
// Sensor-to-tool (hand-eye) calibration by absolute orientation (paper 001, section 3): the same
// physical points measured in the sensor frame and in the tool frame give T_tool_sensor in closed
// form (SVD with the reflection fix, depal::fit_rigid_transform). Pure computation: no I/O.

#include <span>
#include <string>
#include <vector>

#include "depal/geometry/types.hpp"

namespace depal::algo {

struct CalibrationConfig {
  /// Two points closer than this (mm, in either frame) are duplicates: the set is refused.
  double duplicate_tolerance_mm = 1.0;
  /// The points must leave a line by at least this RMS distance (mm, in both frames); a set
  /// closer to a line leaves the rotation about it undetermined and is refused as collinear.
  double min_line_rms_mm = 5.0;
};

struct CalibrationResult {
  bool ok = false;
  std::string reason;  ///< why the set was refused (empty when ok)
  /// Maps sensor coordinates into tool coordinates: p_tool = T_tool_sensor * p_sensor.
  Iso3 T_tool_sensor = Iso3::Identity();
  double rms_mm = 0.0;               ///< RMS of residuals_mm
  std::vector<double> residuals_mm;  ///< |T_tool_sensor * p_sensor_i - p_tool_i| per pair
  /// Per pair i: the same residual with T fitted on all pairs but i (prediction error). NaN when
  /// the remaining pairs are degenerate (e.g. only 2 remain).
  std::vector<double> leave_one_out_mm;
};

/// Least-squares T_tool_sensor from point pairs (p_sensor[i], p_tool[i]) of the same physical
/// point. Refuses (ok = false, reason set) mismatched sizes, fewer than 3 pairs, non-finite
/// coordinates, duplicate points and collinear sets.
CalibrationResult calibrate_sensor_to_tool(std::span<const Vec3> p_sensor,
                                           std::span<const Vec3> p_tool,
                                           const CalibrationConfig& config = {});

/// Sum of squared residuals sum_i |T * p_sensor_i - p_tool_i|^2 (mm^2): the cost minimised above.
double calibration_cost(const Iso3& T_tool_sensor, std::span<const Vec3> p_sensor,
                        std::span<const Vec3> p_tool);

}  // namespace depal::algo
