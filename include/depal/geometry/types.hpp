#pragma once
// Core numeric types and unit conventions of depal.
//
// Internal convention, everywhere below the interfaces layer:
//   * lengths in millimetres, angles in radians;
//   * a transform T_a_b maps coordinates of frame b into frame a: p_a = T_a_b * p_b;
//   * frames: world (pallet frame: origin at the centre of the pallet's top surface, z up),
//     base (robot base), flange, tool, sensor.
// Files, the CLI and the robot protocol use millimetres and degrees; conversion happens at the
// interfaces layer.

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <numbers>

namespace depal {

using Vec2 = Eigen::Vector2d;
using Vec3 = Eigen::Vector3d;
using Mat2 = Eigen::Matrix2d;
using Mat3 = Eigen::Matrix3d;
using Mat4 = Eigen::Matrix4d;
using Quat = Eigen::Quaterniond;
/// Rigid transform (rotation + translation, mm).
using Iso3 = Eigen::Isometry3d;

inline constexpr double kPi = std::numbers::pi;

constexpr double deg2rad(double deg) { return deg * kPi / 180.0; }
constexpr double rad2deg(double rad) { return rad * 180.0 / kPi; }

/// Wraps an angle to (-pi, pi].
double wrap_angle(double rad);

/// Smallest absolute difference between two angles, in [0, pi].
double angle_distance(double a_rad, double b_rad);

}  // namespace depal
