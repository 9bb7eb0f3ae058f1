#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "depal/algorithms/calibration.hpp"
#include "depal/geometry/pose.hpp"

namespace depal::algo {
namespace {

Iso3 truth() {
  return make_pose(Vec3(120.0, -35.0, 210.0),
                   Quat(Eigen::AngleAxisd(0.7, Vec3(0.2, -0.5, 1.0).normalized())));
}

struct Set {
  std::vector<Vec3> s, t;
};

Set make_set(const Iso3& T, const std::vector<Vec3>& p_sensor, double noise, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> n(0.0, noise);
  Set set;
  for (const Vec3& p : p_sensor) {
    set.s.push_back(p);
    set.t.push_back(T * p + Vec3(n(rng), n(rng), n(rng)));
  }
  return set;
}

const std::vector<Vec3> kSpread = {
    {800, -300, 50}, {1400, 200, 60}, {900, 350, -40}, {1300, -250, -30}, {1100, 0, 150}};

TEST(Calibration, ExactPairsRecoverTheTransform) {
  const Set set = make_set(truth(), kSpread, 0.0, 1);
  const auto r = calibrate_sensor_to_tool(set.s, set.t);
  ASSERT_TRUE(r.ok) << r.reason;
  EXPECT_LT((r.T_tool_sensor.matrix() - truth().matrix()).norm(), 1e-9);
  EXPECT_LT(r.rms_mm, 1e-9);
  ASSERT_EQ(r.residuals_mm.size(), 5u);
  ASSERT_EQ(r.leave_one_out_mm.size(), 5u);
  for (double e : r.leave_one_out_mm) EXPECT_LT(e, 1e-9);
}

TEST(Calibration, ResultIsTheLeastSquaresOptimum) {
  const Set set = make_set(truth(), kSpread, 1.0, 7);
  const auto r = calibrate_sensor_to_tool(set.s, set.t);
  ASSERT_TRUE(r.ok);
  const double best = calibration_cost(r.T_tool_sensor, set.s, set.t);
  EXPECT_NEAR(r.rms_mm, std::sqrt(best / 5.0), 1e-9);
  std::mt19937_64 rng(3);
  std::normal_distribution<double> n(0.0, 1.0);
  for (int k = 0; k < 500; ++k) {
    const double scale = k < 250 ? 1e-3 : 1.0;  // tiny and large perturbations
    Iso3 dT = Iso3::Identity();
    dT.linear() = Eigen::AngleAxisd(scale * 0.01 * std::abs(n(rng)),
                                    Vec3(n(rng), n(rng), n(rng)).normalized())
                      .toRotationMatrix();
    dT.translation() = scale * Vec3(n(rng), n(rng), n(rng));
    EXPECT_GE(calibration_cost(dT * r.T_tool_sensor, set.s, set.t), best - 1e-9);
    EXPECT_GE(calibration_cost(r.T_tool_sensor * dT, set.s, set.t), best - 1e-9);
  }
}

TEST(Calibration, LeaveOneOutExposesAnOutlier) {
  Set set = make_set(truth(), kSpread, 0.2, 5);
  set.t[2] += Vec3(0, 0, 25.0);
  const auto r = calibrate_sensor_to_tool(set.s, set.t);
  ASSERT_TRUE(r.ok);
  for (size_t i = 0; i < 5; ++i)
    if (i != 2) {
      EXPECT_LT(r.leave_one_out_mm[i], r.leave_one_out_mm[2]);
    }
  EXPECT_GT(r.leave_one_out_mm[2], 20.0);
}

TEST(Calibration, ThreePairsHaveNoLeaveOneOut) {
  const Set set = make_set(truth(), {kSpread[0], kSpread[1], kSpread[2]}, 0.0, 1);
  const auto r = calibrate_sensor_to_tool(set.s, set.t);
  ASSERT_TRUE(r.ok);
  for (double e : r.leave_one_out_mm) EXPECT_TRUE(std::isnan(e));
}

TEST(Calibration, RefusesDegenerateSets) {
  const Set good = make_set(truth(), kSpread, 0.0, 1);
  const auto refuse = [](const Set& s) { return calibrate_sensor_to_tool(s.s, s.t); };
  Set two{{good.s[0], good.s[1]}, {good.t[0], good.t[1]}};
  EXPECT_FALSE(refuse(two).ok);
  EXPECT_NE(refuse(two).reason.find("at least 3"), std::string::npos);

  const Set line = make_set(truth(), {{0, 0, 0}, {100, 0, 0}, {200, 0.5, 0}, {300, 0, 0}}, 0.0, 1);
  EXPECT_NE(refuse(line).reason.find("collinear"), std::string::npos);

  Set dup = good;
  dup.s[3] = dup.s[1] + Vec3(0.1, 0, 0);
  EXPECT_NE(refuse(dup).reason.find("duplicates"), std::string::npos);

  Set mismatch = good;
  mismatch.t.pop_back();
  EXPECT_NE(refuse(mismatch).reason.find("differ"), std::string::npos);

  Set nan = good;
  nan.t[0].x() = std::nan("");
  EXPECT_NE(refuse(nan).reason.find("not finite"), std::string::npos);
}

TEST(Calibration, MirroredPairsStillGiveARotation) {
  // Tool points mirrored in x: the best proper rotation, never a reflection.
  Set set = make_set(truth(), kSpread, 0.0, 1);
  for (Vec3& t : set.t) t.x() = -t.x();
  const auto r = calibrate_sensor_to_tool(set.s, set.t);
  ASSERT_TRUE(r.ok);
  EXPECT_NEAR(r.T_tool_sensor.linear().determinant(), 1.0, 1e-9);
  EXPECT_GT(r.rms_mm, 1.0);
}

}  // namespace
}  // namespace depal::algo
