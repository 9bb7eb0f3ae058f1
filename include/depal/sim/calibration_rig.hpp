#pragma once
// The paper 001 calibration procedure in simulation: a calibration box is placed at several
// stations (the paper: the four corners and the centre of the pallet); at each the sensor measures
// the box's top-face centre G in the sensor frame, and an operator jogs the tool onto the marks,
// which gives G in the tool frame of the measuring pose. Both measurements carry Gaussian noise.

#include <random>
#include <vector>

#include "depal/geometry/types.hpp"

namespace depal::sim {

/// One measurement station: where the robot holds the tool while the sensor measures, and where
/// the calibration point G is (both in the world = pallet frame).
struct CalibrationStation {
  Iso3 T_world_tool = Iso3::Identity();
  Vec3 p_world = Vec3::Zero();
};

struct CalibrationRigConfig {
  double sensor_noise_mm = 1.0;  ///< 1-sigma per axis of G measured in the sensor frame
  /// 1-sigma per axis of where the jogged tool really is when its console reading is taken
  /// (KUKA KR 15 repeatability is about 0.1 mm).
  double jog_noise_mm = 0.1;
};

struct CalibrationPairs {
  std::vector<Vec3> p_sensor;  ///< measured G per station, sensor frame (mm)
  std::vector<Vec3> p_tool;    ///< measured G per station, tool frame of the measuring pose (mm)
};

/// The paper's stations: G on a box of height box_height_mm at the pallet's four corners (inset
/// by inset_mm from the edges) and centre, all measured from one robot pose T_world_tool.
std::vector<CalibrationStation> paper_calibration_stations(const Vec2& pallet_size_mm,
                                                           double box_height_mm, double inset_mm,
                                                           const Iso3& T_world_tool);

/// The procedure: one calibration object fixed at p_world, measured from 5 robot
/// positions that put it 400-700 mm from the sensor, across -40..40 deg of the scan fan, 100 mm
/// above and below the scan plane and with the tool turned by 0..80 deg about z. The poses are
/// planned with the nominal (CAD) mount T_tool_sensor_nominal; the real one may differ.
std::vector<CalibrationStation> robot_calibration_stations(const Vec3& p_world,
                                                           const Iso3& T_tool_sensor_nominal);

/// Noisy pairs of every station for a sensor mounted at T_tool_sensor (the truth to recover).
CalibrationPairs simulate_calibration(const std::vector<CalibrationStation>& stations,
                                      const Iso3& T_tool_sensor, const CalibrationRigConfig& config,
                                      std::mt19937_64& rng);

}  // namespace depal::sim
