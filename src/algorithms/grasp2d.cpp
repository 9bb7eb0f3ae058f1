#include "depal/algorithms/grasp2d.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <stdexcept>

namespace depal::algo {

void GraspConfig::validate() const {
  auto fail = [](const std::string& what) { throw std::invalid_argument("GraspConfig: " + what); };
  if (!(box_size_mm.allFinite() && box_size_mm.minCoeff() > 0.0)) fail("box size must be > 0");
  if (!(side_margin_mm >= 0.0)) fail("side_margin_mm must be >= 0");
  if (!(pad_size_mm > 0.0) || !(test_clearance_mm >= 0.0)) fail("bad pad size or clearance");
}

Vec3 grasp_in_corner(GraspCase c, double length_mm, double width_mm) {
  return c == GraspCase::kA ? Vec3(0.5 * width_mm, 0.5 * length_mm, 0.0)
                            : Vec3(0.5 * length_mm, 0.5 * width_mm, 0.0);
}

GraspPlan plan_grasp(const Corner& corner, const GraspConfig& config) {
  config.validate();
  GraspPlan p;
  p.length_mm = std::max(config.box_size_mm.x(), config.box_size_mm.y());
  p.width_mm = std::min(config.box_size_mm.x(), config.box_size_mm.y());
  p.height_mm = config.box_size_mm.z();
  const double up = config.plane_to_top_mm < 0.0 ? 0.5 * p.height_mm : config.plane_to_top_mm;

  // x_c, y_c along the sides with x_c x y_c = +z.
  std::array<Vec2, 2> d{Vec2(std::cos(corner.side_rad[0]), std::sin(corner.side_rad[0])),
                        Vec2(std::cos(corner.side_rad[1]), std::sin(corner.side_rad[1]))};
  std::array<double, 2> seen = corner.side_length_mm;
  if (d[0].x() * d[1].y() - d[0].y() * d[1].x() < 0.0) {
    std::swap(d[0], d[1]);
    std::swap(seen[0], seen[1]);
  }
  // Square the frame up: x_c along side 0, y_c perpendicular (the sides are ~90 deg apart).
  const Vec3 x(d[0].x(), d[0].y(), 0.0);
  const Vec3 z = Vec3::UnitZ();
  const Vec3 y = z.cross(x);
  p.T_sensor_corner.linear().col(0) = x;
  p.T_sensor_corner.linear().col(1) = y;
  p.T_sensor_corner.linear().col(2) = z;
  p.T_sensor_corner.translation() = Vec3(corner.position.x(), corner.position.y(), up);

  const double limit = p.width_mm + config.side_margin_mm;
  const bool x_long = seen[0] > limit, y_long = seen[1] > limit;
  if (x_long && !y_long) {
    p.known_case = GraspCase::kB;
    p.case_reason = "x_c side seen longer than W: it is L (case B)";
  } else if (y_long && !x_long) {
    p.known_case = GraspCase::kA;
    p.case_reason = "y_c side seen longer than W: it is L (case A)";
  } else if (x_long && y_long) {
    p.case_reason = "both sides seen longer than W (they run on over neighbours): vacuum test";
  } else {
    p.case_reason = "neither side seen longer than W: vacuum test";
  }
  p.grasp_a_sensor = p.T_sensor_corner * grasp_in_corner(GraspCase::kA, p.length_mm, p.width_mm);
  p.grasp_b_sensor = p.T_sensor_corner * grasp_in_corner(GraspCase::kB, p.length_mm, p.width_mm);
  // The pad centred on the x_c = W line (the box's far edge in case A), half a width into y_c:
  // fully on the top in case B when L - W leaves room for half the pad and the clearance.
  p.test_sensor = p.T_sensor_corner * Vec3(p.width_mm, 0.5 * p.width_mm, 0.0);
  const double half_pad = 0.5 * config.pad_size_mm + config.test_clearance_mm;
  p.test_possible = p.length_mm - p.width_mm >= half_pad && 0.5 * p.width_mm >= half_pad;
  return p;
}

Vec3 grasp_in_tool(const Iso3& T_tool_sensor, const GraspPlan& plan, GraspCase c) {
  return T_tool_sensor * plan.T_sensor_corner * grasp_in_corner(c, plan.length_mm, plan.width_mm);
}

std::optional<GraspCase> orientation_from_vacuum(double vacuum_kpa, const VacuumTestConfig& config) {
  if (!std::isfinite(vacuum_kpa)) return std::nullopt;
  if (vacuum_kpa >= config.sealed_min_kpa) return GraspCase::kB;
  if (vacuum_kpa <= config.leaking_max_kpa) return GraspCase::kA;
  return std::nullopt;
}

}  // namespace depal::algo
