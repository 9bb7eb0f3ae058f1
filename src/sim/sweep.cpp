#include "depal/sim/sweep.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <utility>

namespace depal::sim {

LmsConfig SweepConfig::default_lms() {
  LmsConfig c;
  c.start_angle_deg = -50.0;
  c.step_deg = 0.25;
  c.beam_count = 401;
  c.resolution_mm = 1.0;
  c.random_error_mm = 5.0;
  return c;
}

int SweepConfig::line_count() const {
  return static_cast<int>(std::floor(length_mm / line_spacing_mm + 1e-9)) + 1;
}

void SweepConfig::validate() const {
  auto fail = [](const std::string& what) { throw std::invalid_argument("SweepConfig: " + what); };
  lms.validate();
  if (!start_world.allFinite()) fail("start_world must be finite");
  if (!direction_world.allFinite() || direction_world.norm() < 1e-9)
    fail("direction_world must be non-zero");
  if (std::abs(direction_world.normalized().z()) > 0.99)
    fail("direction_world must not be vertical");
  if (!(line_spacing_mm > 0.0)) fail("line_spacing_mm must be > 0");
  if (!(length_mm >= 0.0) || !std::isfinite(length_mm)) fail("length_mm must be finite and >= 0");
  if (line_count() > 100000) fail("more than 100000 scan lines");
}

SweepSensor::SweepSensor(SweepConfig config) : config_(std::move(config)) {
  config_.validate();
  direction_ = config_.direction_world.normalized();
  // Sensor x (the 0 deg beam) points down, orthogonal to the motion; sensor z is the motion.
  const Vec3 x = (-Vec3::UnitZ() + direction_.z() * direction_).normalized();
  R_world_sensor_.col(0) = x;
  R_world_sensor_.col(1) = direction_.cross(x);
  R_world_sensor_.col(2) = direction_;
}

Iso3 SweepSensor::sensor_pose(int row) const {
  Iso3 T = Iso3::Identity();
  T.linear() = R_world_sensor_;
  T.translation() = config_.start_world + (row * config_.line_spacing_mm) * direction_;
  return T;
}

SweepScan SweepSensor::scan(const Scene& scene) const {
  std::vector<Iso3> poses;
  for (int r = 0; r < config_.line_count(); ++r) poses.push_back(sensor_pose(r));
  return scan(scene, poses);
}

SweepScan SweepSensor::scan(const Scene& scene, std::span<const Iso3> T_world_sensor_rows) const {
  LmsScanner scanner(config_.lms);
  SweepScan out;
  const int rows = static_cast<int>(T_world_sensor_rows.size());
  const int cols = config_.lms.beam_count;
  out.cloud.width = cols;
  out.cloud.height = rows;
  out.cloud.points_mm.assign(static_cast<size_t>(rows) * static_cast<size_t>(cols),
                             Vec3::Constant(std::numeric_limits<double>::quiet_NaN()));
  out.cloud.label.assign(out.cloud.points_mm.size(), 0u);
  out.T_world_sensor.reserve(static_cast<size_t>(rows));
  for (int r = 0; r < rows; ++r) {
    const Iso3& T = T_world_sensor_rows[static_cast<size_t>(r)];
    out.T_world_sensor.push_back(T);
    const PolarScan line = config_.ideal ? scanner.scan_ideal(scene, T) : scanner.scan(scene, T);
    for (int c = 0; c < cols; ++c) {
      const Beam& b = line.beams[static_cast<size_t>(c)];
      const Vec3 dir_world = T.linear() * Vec3(std::cos(b.angle_rad), std::sin(b.angle_rad), 0.0);
      const auto hit = raycast(scene, T.translation(), dir_world, config_.lms.max_range_mm);
      if (hit && hit->what >= 0)
        out.cloud.label[static_cast<size_t>(r * cols + c)] =
            static_cast<std::uint32_t>(hit->what + 1);
      if (b.valid()) out.cloud.at(r, c) = T.translation() + b.range_mm * dir_world;
    }
  }
  return out;
}

std::optional<Vec3> SweepSensor::viewpoint(const Vec3& p_world) const {
  const int rows = config_.line_count();
  const double t = (p_world - config_.start_world).dot(direction_) / config_.line_spacing_mm;
  if (t < -0.5 || t > rows - 0.5) return std::nullopt;
  const int row = std::clamp(static_cast<int>(std::lround(t)), 0, rows - 1);
  const Iso3 T = sensor_pose(row);
  const Vec3 v = T.inverse() * p_world;
  const double range = v.norm();
  if (range < config_.lms.min_range_mm || range > config_.lms.max_range_mm) return std::nullopt;
  const double angle_deg = rad2deg(std::atan2(v.y(), v.x()));
  const double half_step = 0.5 * config_.lms.step_deg;
  const double first = config_.lms.start_angle_deg;
  const double last = first + (config_.lms.beam_count - 1) * config_.lms.step_deg;
  if (angle_deg < first - half_step || angle_deg > last + half_step) return std::nullopt;
  return T.translation();
}

}  // namespace depal::sim
