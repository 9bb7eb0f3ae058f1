#pragma once
// The grasp point of paper 001 (section 2.2, fig. 5) from a detected corner and the known box
// size, and the vacuum-pressure orientation test. Pure computation: no I/O.
//
// Corner frame C: origin at the corner on the box's top surface (the scan plane is
// plane_to_top_mm below it), x_c and y_c along the two sides (away from the corner) with
// z_c = x_c x y_c = z_s (up; the scan plane is horizontal). The box's top-face centre is
//   case A: ^C X_G1 = (W/2, L/2, 0)   (the x_c side is the short one, W)
//   case B: ^C X_G2 = (L/2, W/2, 0)   (the x_c side is the long one, L)
// and in the tool frame ^T X_G = ^T T_S * ^S T_C * ^C X_G  (eq. 2).

#include <optional>
#include <string>

#include "depal/algorithms/corners.hpp"
#include "depal/geometry/types.hpp"

namespace depal::algo {

enum class GraspCase { kA, kB };

struct GraspConfig {
  Vec3 box_size_mm{0.0, 0.0, 0.0};  ///< L >= W (sorted on use), H: full box size
  /// Distance from the scan plane up to the box top (mm); negative = H / 2 (eq. 1: the sensor
  /// scans at the layer's mid height).
  double plane_to_top_mm = -1.0;
  /// A seen side longer than W + this (mm) must be the long side L: the case is then known.
  double side_margin_mm = 20.0;
  /// Side of the square vacuum pad (mm) and the clearance kept from box edges for the test.
  double pad_size_mm = 100.0;
  double test_clearance_mm = 10.0;
  /// Throws std::invalid_argument naming the first bad field.
  void validate() const;
};

struct GraspPlan {
  Iso3 T_sensor_corner = Iso3::Identity();  ///< ^S T_C
  double length_mm = 0.0, width_mm = 0.0, height_mm = 0.0;  ///< L >= W, H
  /// The case known from the seen side lengths; nullopt = run the vacuum test.
  std::optional<GraspCase> known_case;
  std::string case_reason;  ///< why the case is known or not
  Vec3 grasp_a_sensor = Vec3::Zero();  ///< ^S X_G1 (mm)
  Vec3 grasp_b_sensor = Vec3::Zero();  ///< ^S X_G2 (mm)
  /// Vacuum test pad centre ^S X_T: on the box top when the case is B, straddling the box's far
  /// x_c edge when it is A (paper: "assuming that the orientation case is B").
  Vec3 test_sensor = Vec3::Zero();
  /// False when L - W is too small for the pad to tell the cases apart; the two grasp points
  /// then differ by at most (L - W) / sqrt(2).
  bool test_possible = false;
  const Vec3& grasp_sensor(GraspCase c) const { return c == GraspCase::kA ? grasp_a_sensor : grasp_b_sensor; }
};

/// ^C X_G of a case (eq. 2's right-most factor), mm.
Vec3 grasp_in_corner(GraspCase c, double length_mm, double width_mm);

GraspPlan plan_grasp(const Corner& corner, const GraspConfig& config);

/// ^T X_G = ^T T_S * ^S T_C * ^C X_G (eq. 2), mm.
Vec3 grasp_in_tool(const Iso3& T_tool_sensor, const GraspPlan& plan, GraspCase c);

/// The vacuum test reading: the vacuum level in the pad at the test position (kPa below ambient,
/// the gripper's vacuum_kpa). High = sealed on the box top = the paper's "low pressure" = case B;
/// low = leaking over the case-A edge = case A; in between or not finite = no decision (repeat
/// the test or refuse, never guess).
struct VacuumTestConfig {
  double sealed_min_kpa = 40.0;   ///< at or above: sealed
  double leaking_max_kpa = 15.0;  ///< at or below: leaking
};
std::optional<GraspCase> orientation_from_vacuum(double vacuum_kpa, const VacuumTestConfig& config);

}  // namespace depal::algo
