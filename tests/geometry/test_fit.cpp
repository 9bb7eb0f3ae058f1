#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "depal/geometry/fit.hpp"
#include "depal/geometry/pose.hpp"

namespace depal {
namespace {

TEST(FitLine2, RecoversLineThroughNoisyPoints) {
  std::mt19937 rng(3);
  std::normal_distribution<double> n(0.0, 0.5);
  const Vec2 p0(100.0, -20.0);
  const Vec2 d = Vec2(1.0, 2.0).normalized();
  std::vector<Vec2> pts;
  for (int i = 0; i < 200; ++i) pts.push_back(p0 + d * i + Vec2(-d.y(), d.x()) * n(rng));
  const auto line = fit_line2(pts);
  ASSERT_TRUE(line);
  EXPECT_NEAR(std::abs(line->direction.dot(d)), 1.0, 1e-5);
  EXPECT_NEAR(line->signed_distance(p0), 0.0, 0.2);
  EXPECT_NEAR(line->rms, 0.5, 0.1);
}

TEST(FitLine2, RejectsDegenerateInput) {
  std::vector<Vec2> one{Vec2(1, 1)};
  EXPECT_FALSE(fit_line2(one));
  std::vector<Vec2> same{Vec2(1, 1), Vec2(1, 1)};
  EXPECT_FALSE(fit_line2(same));
}

TEST(LineMoments, AxisIsTheUnnormalisedLine) {
  std::mt19937 rng(5);
  std::normal_distribution<double> n(0.0, 2.0);
  const Vec2 d = Vec2(-3.0, 1.0).normalized();  // the fitted direction comes out with x >= 0
  const Vec2 normal(-d.y(), d.x());
  LineMoments m{Vec2(500.0, 200.0)};
  double lmax_ref = 0.0;
  for (int i = 0; i < 50; ++i) {
    const double t = 4.0 * (i - 24.5);  // centred: the scatter along the line is sum t^2
    m.add(Vec2(520.0, 190.0) + t * d + n(rng) * normal);
    lmax_ref += t * t;
  }
  const auto a = m.axis();
  const auto l = m.line();
  ASSERT_TRUE(a && l);
  EXPECT_EQ(a->centroid, l->point);
  EXPECT_GE(a->axis.x(), 0.0);
  EXPECT_EQ(a->axis.normalized(), l->direction);  // line() normalises exactly this axis
  EXPECT_NEAR(std::sqrt(a->lmin / m.w), l->rms, 1e-12);
  EXPECT_NEAR(l->rms, 2.0, 0.5);
  EXPECT_NEAR(a->lmax, lmax_ref, 0.01 * lmax_ref);
  LineMoments same{Vec2(1, 1)};
  same.add(Vec2(1, 1));
  same.add(Vec2(1, 1));
  EXPECT_FALSE(same.axis());
  EXPECT_FALSE(same.line());
}
TEST(Intersect, PerpendicularLines) {
  Line2 a, b;
  a.normal = Vec2(0, 1);
  a.offset = 5;
  b.normal = Vec2(1, 0);
  b.offset = -3;
  const auto p = intersect(a, b);
  ASSERT_TRUE(p);
  EXPECT_NEAR(p->x(), -3.0, 1e-12);
  EXPECT_NEAR(p->y(), 5.0, 1e-12);
  EXPECT_FALSE(intersect(a, a));
}

TEST(FitPlane, RecoversTiltedPlaneAndRejectsCollinear) {
  const Vec3 n = Vec3(0.1, -0.2, 1.0).normalized();
  const Vec3 u = n.unitOrthogonal(), v = n.cross(u);
  std::vector<Vec3> pts;
  for (int i = 0; i < 10; ++i)
    for (int j = 0; j < 10; ++j) pts.push_back(Vec3(5, 5, 50) + u * i * 10 + v * j * 7);
  const auto plane = fit_plane(pts);
  ASSERT_TRUE(plane);
  EXPECT_NEAR(std::abs(plane->normal.dot(n)), 1.0, 1e-9);
  EXPECT_NEAR(plane->rms, 0.0, 1e-6);
  std::vector<Vec3> line{Vec3(0, 0, 0), Vec3(1, 1, 1), Vec3(2, 2, 2), Vec3(3, 3, 3)};
  EXPECT_FALSE(fit_plane(line));
}

TEST(FitRigidTransform, ExactRecoveryAndReflectionFix) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-500.0, 500.0);
  const Iso3 T =
      make_pose(Vec3(10, -20, 300), Quat(Eigen::AngleAxisd(0.7, Vec3(1, 2, 3).normalized())));
  std::vector<Vec3> from, to;
  for (int i = 0; i < 6; ++i) {
    from.emplace_back(u(rng), u(rng), u(rng));
    to.push_back(T * from.back());
  }
  const auto est = fit_rigid_transform(from, to);
  ASSERT_TRUE(est);
  EXPECT_LT((est->matrix() - T.matrix()).norm(), 1e-9);
  EXPECT_GT(est->linear().determinant(), 0.0);
  // Planar points (all z = 0): the SVD has a null direction and a naive solution may reflect.
  std::vector<Vec3> pf, pt;
  for (int i = 0; i < 5; ++i) {
    pf.emplace_back(u(rng), u(rng), 0.0);
    pt.push_back(T * pf.back());
  }
  const auto planar = fit_rigid_transform(pf, pt);
  ASSERT_TRUE(planar);
  EXPECT_LT((planar->matrix() - T.matrix()).norm(), 1e-8);
}

TEST(FitRigidTransform, RefusesCollinearAndTooFew) {
  std::vector<Vec3> a{Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(2, 0, 0)};
  EXPECT_FALSE(fit_rigid_transform(a, a));
  std::vector<Vec3> b{Vec3(0, 0, 0), Vec3(1, 0, 0)};
  EXPECT_FALSE(fit_rigid_transform(b, b));
}

TEST(FitLine3, ClosestPointsOfSkewLines) {
  Line3 a{Vec3(0, 0, 0), Vec3(1, 0, 0), 0.0};
  Line3 b{Vec3(0, 0, 10), Vec3(0, 1, 0), 0.0};
  const auto cp = closest_points(a, b);
  ASSERT_TRUE(cp);
  EXPECT_NEAR(cp->distance, 10.0, 1e-12);
  EXPECT_LT((cp->on_a - Vec3(0, 0, 0)).norm(), 1e-12);
  std::vector<Vec3> pts{Vec3(0, 0, 0), Vec3(1, 1, 1), Vec3(2, 2, 2)};
  const auto l = fit_line3(pts);
  ASSERT_TRUE(l);
  EXPECT_NEAR(std::abs(l->direction.dot(Vec3(1, 1, 1).normalized())), 1.0, 1e-12);
}

}  // namespace
}  // namespace depal
