#include <gtest/gtest.h>

#include <random>

#include "depal/algorithms/robust_line.hpp"

namespace depal::algo {
namespace {

TEST(RobustLine, FindsTheLineDespiteOutliers) {
  std::mt19937 rng(7);
  std::normal_distribution<double> noise(0.0, 2.0);
  std::uniform_real_distribution<double> box(-300.0, 300.0);
  const Vec3 p0(10, 20, 500), d = Vec3(1, 2, 0.1).normalized();
  std::vector<Vec3> pts;
  for (int i = 0; i < 120; ++i)
    pts.push_back(p0 + (i * 3.0) * d + Vec3(noise(rng), noise(rng), noise(rng)));
  for (int i = 0; i < 60; ++i) pts.push_back(p0 + Vec3(box(rng), box(rng), box(rng)));
  const auto fit = robust_fit_line3(pts, RobustLineConfig{});
  ASSERT_TRUE(fit);
  EXPECT_GT(std::abs(fit->line.direction.dot(d)), std::cos(deg2rad(1.0)));
  EXPECT_LT(fit->line.distance(p0), 3.0);
  EXPECT_GE(fit->inliers.size(), 115u);
  EXPECT_LE(fit->inliers.size(), 135u);
  // The least-squares fit of all points is far off: the robust fit is needed.
  const auto ls = fit_line3(pts);
  ASSERT_TRUE(ls);
  EXPECT_LT(std::abs(ls->direction.dot(d)), std::cos(deg2rad(3.0)));
}

TEST(RobustLine, AnLShapeGivesItsLongerArm) {
  std::vector<Vec3> pts;
  for (int i = 0; i < 80; ++i) pts.emplace_back(i * 5.0, 0.0, 100.0);  // 400 mm along x
  for (int i = 1; i < 40; ++i) pts.emplace_back(0.0, i * 5.0, 100.0);  // 200 mm along y
  const auto fit = robust_fit_line3(pts, RobustLineConfig{});
  ASSERT_TRUE(fit);
  EXPECT_GT(std::abs(fit->line.direction.x()), std::cos(deg2rad(0.5)));
  EXPECT_LT(fit->line.distance(Vec3(200, 0, 100)), 0.5);
}

TEST(RobustLine, LocalPairsFollowOneOfTwoParallelEdges) {
  // What is left of a box outline's component once its long sides are taken: its two short
  // sides (120 mm), 300 mm apart. Most pairs far enough apart join the two sides and point
  // across them; local pairs lie on one side.
  std::mt19937 rng(3);
  std::normal_distribution<double> noise(0.0, 2.0);
  std::vector<Vec3> pts;
  for (double x : {0.0, 300.0})
    for (int i = 0; i < 30; ++i)
      pts.emplace_back(x + noise(rng), i * 4.0 + noise(rng), 1500.0 + noise(rng));
  RobustLineConfig paper;
  const auto across = robust_fit_line3(pts, paper);
  ASSERT_TRUE(across);
  EXPECT_LT(std::abs(across->line.direction.y()), std::cos(deg2rad(10.0)));
  RobustLineConfig local;
  local.max_pair_distance_mm = 120.0;
  const auto fit = robust_fit_line3(pts, local);
  ASSERT_TRUE(fit);
  EXPECT_GT(std::abs(fit->line.direction.y()), std::cos(deg2rad(3.0)));
  EXPECT_GE(fit->inliers.size(), 28u);
  EXPECT_LE(fit->inliers.size(), 30u);
}

TEST(RobustLine, DegenerateInput) {
  EXPECT_FALSE(robust_fit_line3(std::vector<Vec3>{}, RobustLineConfig{}));
  EXPECT_FALSE(robust_fit_line3(std::vector<Vec3>{Vec3::Zero()}, RobustLineConfig{}));
  // All points within min_pair_distance: no pair is long enough.
  EXPECT_FALSE(robust_fit_line3(std::vector<Vec3>{Vec3::Zero(), Vec3(1, 0, 0), Vec3(2, 0, 0)},
                                RobustLineConfig{}));
}

}  // namespace
}  // namespace depal::algo
