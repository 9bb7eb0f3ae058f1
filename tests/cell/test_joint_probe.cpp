#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "depal/cell/joint_probe.hpp"

namespace depal::cell {
namespace {

const std::vector<Vec3> kModels{Vec3(400, 300, 180), Vec3(300, 200, 120)};  // carton, tray

// A carton top (400 x 300) is also two trays (200 + 200 along its length, 300 across): one joint,
// across the length through the centre. A tray top is no grid of either model.
TEST(JointProbe, ACartonTopIsProbedWhereTwoTraysWouldMeet) {
  const auto p = joint_probe_points(Vec2(400, 300), kModels, 35.0);
  ASSERT_EQ(p.size(), 1u);
  EXPECT_NEAR(p[0].x(), 0.0, 1e-9);
  EXPECT_NEAR(p[0].y(), 0.0, 1e-9);
  EXPECT_TRUE(joint_probe_points(Vec2(300, 200), kModels, 35.0).empty());
  // The same face measured the other way round: the joint is across its second side.
  const auto q = joint_probe_points(Vec2(300, 400), kModels, 35.0);
  ASSERT_EQ(q.size(), 1u);
  EXPECT_NEAR(q[0].norm(), 0.0, 1e-9);
}

// Property: every joint line of every model grid that makes the face passes through a probe
// point, and each point lies on the face with room for a 100 mm cup across the line.
TEST(JointProbe, EveryJointLineOfEveryGridPassesThroughAProbe) {
  const std::vector<Vec3> models{Vec3(200, 150, 100), Vec3(290, 130, 90)};
  for (const Vec2& face : {Vec2(600, 300), Vec2(400, 450), Vec2(580, 260), Vec2(870, 260)}) {
    const auto p = joint_probe_points(face, models, 20.0);
    int lines = 0;
    for (const Vec3& s : models)
      for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j) {
          if (i == j) continue;
          const auto parts = [](double side, double part) {
            const long n = std::lround(side / part);
            return n >= 1 && std::abs(side - n * part) <= 20.0 ? static_cast<int>(n) : 0;
          };
          const int n = parts(face.x(), s[i]), k = parts(face.y(), s[j]);
          if (n * k < 2) continue;
          for (int t = 1; t < n; ++t, ++lines) {
            const double u = -0.5 * face.x() + face.x() * t / n;
            bool hit = false;
            for (const Vec2& q : p) hit = hit || std::abs(q.x() - u) < 20.0;
            EXPECT_TRUE(hit) << "face " << face.transpose() << " line u = " << u;
          }
          for (int t = 1; t < k; ++t, ++lines) {
            const double v = -0.5 * face.y() + face.y() * t / k;
            bool hit = false;
            for (const Vec2& q : p) hit = hit || std::abs(q.y() - v) < 20.0;
            EXPECT_TRUE(hit) << "face " << face.transpose() << " line v = " << v;
          }
        }
    EXPECT_GT(lines, 0) << face.transpose();  // every face here has some grid
    for (const Vec2& q : p) {
      EXPECT_LE(std::abs(q.x()), 0.5 * face.x() - 50.0) << face.transpose();
      EXPECT_LE(std::abs(q.y()), 0.5 * face.y() - 50.0) << face.transpose();
    }
  }
}

// A 3 x 2 grid of 200 x 200 parts (their height makes no grid): two joints across u, one across
// v, paired into two probes.
TEST(JointProbe, PairsLinesOfBothDirections) {
  const auto p = joint_probe_points(Vec2(600, 400), std::vector<Vec3>{Vec3(200, 200, 170)}, 10.0);
  ASSERT_EQ(p.size(), 2u);
  EXPECT_NEAR(p[0].x(), -100.0, 1e-9);
  EXPECT_NEAR(p[1].x(), 100.0, 1e-9);
  EXPECT_NEAR(p[0].y(), 0.0, 1e-9);
  EXPECT_NEAR(p[1].y(), 0.0, 1e-9);
}

// Two models that both make the face of two parts have the same joint: one probe.
TEST(JointProbe, ProbesAJointSharedByTwoModelsOnce) {
  const auto p = joint_probe_points(
      Vec2(400, 300), std::vector<Vec3>{Vec3(200, 300, 170), Vec3(195, 300, 175)}, 20.0);
  ASSERT_EQ(p.size(), 1u);
  EXPECT_NEAR(p[0].norm(), 0.0, 1e-9);
}

}  // namespace
}  // namespace depal::cell
