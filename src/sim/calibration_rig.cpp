#include "depal/sim/calibration_rig.hpp"

#include <cmath>

#include "depal/geometry/pose.hpp"

namespace depal::sim {

std::vector<CalibrationStation> paper_calibration_stations(const Vec2& pallet_size_mm,
                                                           double box_height_mm, double inset_mm,
                                                           const Iso3& T_world_tool) {
  const double hx = 0.5 * pallet_size_mm.x() - inset_mm, hy = 0.5 * pallet_size_mm.y() - inset_mm;
  const double xs[5] = {-hx, hx, hx, -hx, 0.0}, ys[5] = {-hy, -hy, hy, hy, 0.0};
  std::vector<CalibrationStation> stations;
  for (int i = 0; i < 5; ++i) stations.push_back({T_world_tool, Vec3(xs[i], ys[i], box_height_mm)});
  return stations;
}

std::vector<CalibrationStation> robot_calibration_stations(const Vec3& p_world,
                                                           const Iso3& T_tool_sensor_nominal) {
  // Object position in the sensor frame per station: range, bearing in the fan, height.
  const double range_mm[5] = {400, 700, 400, 700, 550};
  const double bearing_deg[5] = {-40, -20, 0, 20, 40};
  const double height_mm[5] = {-100, 100, 0, 100, -100};
  std::vector<CalibrationStation> stations;
  for (int i = 0; i < 5; ++i) {
    const double a = deg2rad(bearing_deg[i]);
    const Vec3 p_sensor(range_mm[i] * std::cos(a), range_mm[i] * std::sin(a), height_mm[i]);
    Iso3 T_world_sensor = Iso3::Identity();
    T_world_sensor.linear() = rot_z(deg2rad(20.0 * i));
    T_world_sensor.translation() = p_world - T_world_sensor.linear() * p_sensor;
    stations.push_back({T_world_sensor * T_tool_sensor_nominal.inverse(), p_world});
  }
  return stations;
}

CalibrationPairs simulate_calibration(const std::vector<CalibrationStation>& stations,
                                      const Iso3& T_tool_sensor, const CalibrationRigConfig& config,
                                      std::mt19937_64& rng) {
  std::normal_distribution<double> unit(0.0, 1.0);
  const auto noise = [&](double sigma) -> Vec3 {
    return sigma * Vec3(unit(rng), unit(rng), unit(rng));
  };
  CalibrationPairs pairs;
  for (const CalibrationStation& s : stations) {
    const Iso3 T_sensor_world = (s.T_world_tool * T_tool_sensor).inverse();
    pairs.p_sensor.push_back(T_sensor_world * s.p_world + noise(config.sensor_noise_mm));
    // The operator's jog error is a world-frame offset of where the tool really ends up.
    const Vec3 p_jogged = s.p_world + noise(config.jog_noise_mm);
    pairs.p_tool.push_back(s.T_world_tool.inverse() * p_jogged);
  }
  return pairs;
}

}  // namespace depal::sim
