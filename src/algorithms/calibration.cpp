#include "depal/algorithms/calibration.hpp"

#include <cmath>
#include <limits>

#include "depal/geometry/fit.hpp"

namespace depal::algo {

namespace {

/// Why a point set in one frame cannot anchor a rigid fit; empty when it can.
std::string degeneracy(std::span<const Vec3> points, const char* frame,
                       const CalibrationConfig& config) {
  for (size_t i = 0; i < points.size(); ++i) {
    if (!points[i].allFinite())
      return std::string(frame) + " point " + std::to_string(i) + " is not finite";
    for (size_t j = 0; j < i; ++j)
      if ((points[i] - points[j]).norm() < config.duplicate_tolerance_mm)
        return std::string(frame) + " points " + std::to_string(j) + " and " + std::to_string(i) +
               " are duplicates (closer than " + std::to_string(config.duplicate_tolerance_mm) +
               " mm)";
  }
  const auto line = fit_line3(points);
  if (!line || line->rms < config.min_line_rms_mm)
    return std::string(frame) + " points are collinear (RMS distance from their best line " +
           std::to_string(line ? line->rms : 0.0) + " mm < " +
           std::to_string(config.min_line_rms_mm) + " mm)";
  return {};
}

double residual(const Iso3& T, const Vec3& p_sensor, const Vec3& p_tool) {
  return (T * p_sensor - p_tool).norm();
}

}  // namespace

double calibration_cost(const Iso3& T_tool_sensor, std::span<const Vec3> p_sensor,
                        std::span<const Vec3> p_tool) {
  double sum = 0.0;
  for (size_t i = 0; i < p_sensor.size(); ++i)
    sum += (T_tool_sensor * p_sensor[i] - p_tool[i]).squaredNorm();
  return sum;
}

CalibrationResult calibrate_sensor_to_tool(std::span<const Vec3> p_sensor,
                                           std::span<const Vec3> p_tool,
                                           const CalibrationConfig& config) {
  CalibrationResult r;
  if (p_sensor.size() != p_tool.size()) {
    r.reason = "sensor and tool point counts differ (" + std::to_string(p_sensor.size()) + " vs " +
               std::to_string(p_tool.size()) + ")";
    return r;
  }
  if (p_sensor.size() < 3) {
    r.reason = "need at least 3 point pairs, got " + std::to_string(p_sensor.size());
    return r;
  }
  for (const auto& [points, frame] : {std::pair{p_sensor, "sensor"}, std::pair{p_tool, "tool"}}) {
    r.reason = degeneracy(points, frame, config);
    if (!r.reason.empty()) return r;
  }
  const auto T = fit_rigid_transform(p_sensor, p_tool);
  if (!T) {
    r.reason = "absolute orientation failed (degenerate point set)";
    return r;
  }
  r.ok = true;
  r.T_tool_sensor = *T;
  const size_t n = p_sensor.size();
  double sum_sq = 0.0;
  for (size_t i = 0; i < n; ++i) {
    r.residuals_mm.push_back(residual(*T, p_sensor[i], p_tool[i]));
    sum_sq += r.residuals_mm.back() * r.residuals_mm.back();
  }
  r.rms_mm = std::sqrt(sum_sq / static_cast<double>(n));
  std::vector<Vec3> rest_sensor, rest_tool;
  for (size_t i = 0; i < n; ++i) {
    rest_sensor.clear();
    rest_tool.clear();
    for (size_t j = 0; j < n; ++j) {
      if (j == i) continue;
      rest_sensor.push_back(p_sensor[j]);
      rest_tool.push_back(p_tool[j]);
    }
    const bool usable = degeneracy(rest_sensor, "sensor", config).empty() &&
                        degeneracy(rest_tool, "tool", config).empty();
    const auto Ti = usable ? fit_rigid_transform(rest_sensor, rest_tool) : std::nullopt;
    r.leave_one_out_mm.push_back(Ti ? residual(*Ti, p_sensor[i], p_tool[i])
                                    : std::numeric_limits<double>::quiet_NaN());
  }
  return r;
}

}  // namespace depal::algo
