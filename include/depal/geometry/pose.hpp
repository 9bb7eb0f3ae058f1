#pragma once
// Pose construction and conversion between representations.

#include <array>

#include "depal/geometry/types.hpp"

namespace depal {

/// Builds a rigid transform from a translation (mm) and a unit quaternion (w, x, y, z).
/// The quaternion is normalised; a zero quaternion is the caller's error (see is_valid_quaternion).
Iso3 make_pose(const Vec3& position_mm, const Quat& rotation);

/// True when q has finite components and a non-zero norm (it is normalised on use).
/// Rejects NaN, infinities and the zero quaternion.
bool is_valid_quaternion(const Quat& q);

/// Rotation about the world z axis by yaw_rad.
Mat3 rot_z(double yaw_rad);

/// KUKA A, B, C Euler angles (radians): R = Rz(A) * Ry(B) * Rx(C).
struct KukaAbc {
  double a_rad = 0.0;  ///< about z
  double b_rad = 0.0;  ///< about y
  double c_rad = 0.0;  ///< about x
};

Mat3 rotation_from_kuka(const KukaAbc& abc);

/// Inverse of rotation_from_kuka; B is returned in [-pi/2, pi/2]. At gimbal lock (|B| = 90 deg)
/// C is set to 0 and A absorbs the remaining rotation.
KukaAbc kuka_from_rotation(const Mat3& R);

/// Angle (radians, [0, pi]) of the relative rotation Ra^T Rb.
double rotation_angle_between(const Mat3& Ra, const Mat3& Rb);

/// Row-major 4x4 matrix of a transform (for files).
std::array<double, 16> to_row_major(const Iso3& T);

}  // namespace depal
