#include "depal/geometry/pose.hpp"

#include <cmath>

namespace depal {

double wrap_angle(double rad) {
  double r = std::remainder(rad, 2.0 * kPi);
  if (r <= -kPi) r += 2.0 * kPi;
  return r;
}

double angle_distance(double a_rad, double b_rad) { return std::abs(wrap_angle(a_rad - b_rad)); }

Iso3 make_pose(const Vec3& position_mm, const Quat& rotation) {
  Iso3 T = Iso3::Identity();
  T.linear() = rotation.normalized().toRotationMatrix();
  T.translation() = position_mm;
  return T;
}

bool is_valid_quaternion(const Quat& q) {
  const double n = q.coeffs().norm();
  return std::isfinite(n) && n > 1e-9;
}

Mat3 rot_z(double yaw_rad) { return Eigen::AngleAxisd(yaw_rad, Vec3::UnitZ()).toRotationMatrix(); }

Mat3 rotation_from_kuka(const KukaAbc& abc) {
  return (Eigen::AngleAxisd(abc.a_rad, Vec3::UnitZ()) * Eigen::AngleAxisd(abc.b_rad, Vec3::UnitY()) *
          Eigen::AngleAxisd(abc.c_rad, Vec3::UnitX()))
      .toRotationMatrix();
}

KukaAbc kuka_from_rotation(const Mat3& R) {
  KukaAbc abc;
  // R = Rz(A) Ry(B) Rx(C): R(2,0) = -sin B, R(2,1) = cos B sin C, R(2,2) = cos B cos C,
  // R(1,0) = sin A cos B, R(0,0) = cos A cos B.
  const double cb = std::hypot(R(0, 0), R(1, 0));
  abc.b_rad = std::atan2(-R(2, 0), cb);
  if (cb > 1e-9) {
    abc.a_rad = std::atan2(R(1, 0), R(0, 0));
    abc.c_rad = std::atan2(R(2, 1), R(2, 2));
  } else {
    // Gimbal lock: only A - C (B = +90) or A + C (B = -90) is defined; put it all in A.
    // With C = 0: R(0,1) = -sin A, R(1,1) = cos A.
    abc.c_rad = 0.0;
    abc.a_rad = std::atan2(-R(0, 1), R(1, 1));
  }
  return abc;
}

double rotation_angle_between(const Mat3& Ra, const Mat3& Rb) {
  const Mat3 Rd = Ra.transpose() * Rb;
  const double c = std::clamp((Rd.trace() - 1.0) / 2.0, -1.0, 1.0);
  return std::acos(c);
}

std::array<double, 16> to_row_major(const Iso3& T) {
  std::array<double, 16> m{};
  const Mat4 M = T.matrix();
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) m[static_cast<size_t>(r * 4 + c)] = M(r, c);
  return m;
}

}  // namespace depal
