#include <gtest/gtest.h>

#include <random>

#include "depal/algorithms/box_hypothesis.hpp"
#include "depal/geometry/pose.hpp"

namespace depal::algo {
namespace {

Mat3 random_rotation(std::mt19937& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  return Quat(n(rng), n(rng), n(rng), n(rng)).normalized().toRotationMatrix();
}

TEST(BoxHypothesis, RotationFromDirectionsRecoversAnExactRotation) {
  std::mt19937 rng(3);
  for (int i = 0; i < 50; ++i) {
    const Mat3 R = random_rotation(rng);
    const Vec3 a = Vec3::UnitX(), b = Vec3(0.3, 1.0, -0.2).normalized();
    const Vec3 from[2] = {a, b};
    const Vec3 to[2] = {R * a, R * b};
    const auto got = rotation_from_directions(from, to);
    ASSERT_TRUE(got);
    EXPECT_LT(rotation_angle_between(*got, R), 1e-6);
  }
}

TEST(BoxHypothesis, RotationFromParallelDirectionsIsRefused) {
  const Vec3 from[2] = {Vec3::UnitX(), Vec3::UnitX()};
  const Vec3 to[2] = {Vec3::UnitY(), Vec3::UnitY()};
  EXPECT_FALSE(rotation_from_directions(from, to));
}

TEST(BoxHypothesis, MatchingTheSceneImageOfAnLfsGivesTheBoxPose) {
  const std::vector<BoxModel> models{{"carton", Vec3(400, 300, 180)}};
  const auto db = build_model_database(models);
  std::mt19937 rng(5);
  for (size_t l = 0; l < db.lfs.size(); ++l) {
    Iso3 T = Iso3::Identity();
    T.linear() = random_rotation(rng);
    T.translation() = Vec3(120, -40, 700);
    const LocalFeatureSet& lfs = db.lfs[l];
    SceneVertex v;
    v.position = T * lfs.vertex_mm;
    v.dir1 = T.linear() * lfs.dir1;
    v.dir2 = T.linear() * lfs.dir2;
    const auto h = make_hypothesis(v, db, static_cast<int>(l));
    ASSERT_TRUE(h);
    // The box is symmetric: compare the corner sets, not the frames.
    for (const Vec3& c : db.models[0].corners) {
      double best = 1e9;
      for (const Vec3& d : db.models[0].corners)
        best = std::min(best, (h->T_scene_model * c - T * d).norm());
      EXPECT_LT(best, 1e-6);
    }
    EXPECT_LT(h->match_error, 1e-9);
  }
}

TEST(BoxHypothesis, NoisyEdgesGiveTheLeastSquaresRotation) {
  // Edges 2 degrees off perpendicular: the fit splits the error between both (eq. 1).
  const Vec3 from[2] = {Vec3::UnitX(), Vec3::UnitY()};
  const double e = deg2rad(2.0);
  const Vec3 to[2] = {Vec3::UnitX(), Vec3(-std::sin(e), std::cos(e), 0.0)};
  const auto R = rotation_from_directions(from, to);
  ASSERT_TRUE(R);
  EXPECT_NEAR(rotation_angle_between(*R, Mat3::Identity()), e / 2.0, 1e-6);
}

}  // namespace
}  // namespace depal::algo
