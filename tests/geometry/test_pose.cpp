#include "depal/geometry/pose.hpp"

#include <gtest/gtest.h>

#include <random>

namespace depal {
namespace {

TEST(Kuka, RoundTripOverRandomAngles) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> a(-kPi, kPi), b(-kPi / 2 + 0.01, kPi / 2 - 0.01);
  for (int i = 0; i < 1000; ++i) {
    const KukaAbc in{a(rng), b(rng), a(rng)};
    const Mat3 R = rotation_from_kuka(in);
    const KukaAbc out = kuka_from_rotation(R);
    EXPECT_LT((rotation_from_kuka(out) - R).norm(), 1e-9);
    EXPECT_NEAR(angle_distance(in.a_rad, out.a_rad), 0.0, 1e-9);
  }
}

TEST(Kuka, ConventionIsZyx) {
  // A = 90 deg alone rotates x onto y.
  const Mat3 R = rotation_from_kuka({deg2rad(90), 0, 0});
  EXPECT_LT((R * Vec3::UnitX() - Vec3::UnitY()).norm(), 1e-12);
  // Gimbal lock still reproduces the rotation.
  const Mat3 G = rotation_from_kuka({0.3, kPi / 2, 0.1});
  EXPECT_LT((rotation_from_kuka(kuka_from_rotation(G)) - G).norm(), 1e-9);
}

TEST(Angles, WrapAndDistance) {
  EXPECT_NEAR(wrap_angle(3 * kPi), kPi, 1e-12);
  EXPECT_NEAR(wrap_angle(-kPi), kPi, 1e-12);
  EXPECT_NEAR(angle_distance(deg2rad(179), deg2rad(-179)), deg2rad(2), 1e-12);
}

TEST(Pose, MakePoseNormalisesAndValidates) {
  const Iso3 T = make_pose(Vec3(1, 2, 3), Quat(2.0, 0.0, 0.0, 0.0));
  EXPECT_LT((T.linear() - Mat3::Identity()).norm(), 1e-12);
  EXPECT_FALSE(is_valid_quaternion(Quat(0, 0, 0, 0)));
  EXPECT_FALSE(is_valid_quaternion(Quat(std::nan(""), 0, 0, 0)));
  const auto m = to_row_major(T);
  EXPECT_EQ(m[3], 1.0);
  EXPECT_EQ(m[7], 2.0);
  EXPECT_EQ(m[15], 1.0);
}

}  // namespace
}  // namespace depal
