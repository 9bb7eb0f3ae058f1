#include <gtest/gtest.h>

#include <algorithm>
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

namespace depal::algo {
namespace {

FaceRegion region(const Vec2& size, double yaw) {
  FaceRegion f;
  f.plane.normal = Vec3::UnitZ();
  f.centre = Vec3(100.0, -40.0, 300.0);
  f.u = Vec3(std::cos(yaw), std::sin(yaw), 0.0);
  f.v = Vec3::UnitZ().cross(f.u);
  f.size_mm = size;
  return f;
}

const ModelDatabase& two_models() {
  static const ModelDatabase db = build_model_database(
      std::vector<BoxModel>{{"carton", Vec3(400, 300, 180)}, {"tray", Vec3(300, 200, 120)}});
  return db;
}

TEST(BoxHypothesis, AFaceRegionGivesTheBoxesWhoseFaceFitsItLargerFacesFirst) {
  // 285 x 188 (a tray top measured inside its sides) also fits a carton's end (300 x 180): the
  // tray top (the larger face) comes first, standing on the region's plane.
  const FaceRegion f = region(Vec2(285, 188), 0.4);
  const auto hyps = hypotheses_from_region(f, two_models(), RegionHypothesisConfig{});
  ASSERT_GE(hyps.size(), 2u);
  EXPECT_EQ(two_models().models[static_cast<size_t>(hyps[0].model)].model.name, "tray");
  for (const RegionHypothesis& h : hyps) {
    const Mat3 R = h.box.T_world_box.linear();
    EXPECT_NEAR(R.determinant(), 1.0, 1e-9);
    // The face in the region's plane is its top: the box lies below the plane.
    double top = -1e9;
    for (const Vec3& c : h.box.corners_world()) top = std::max(top, c.z());
    EXPECT_NEAR(top, 300.0, 1e-6);
    if (!h.partial) {
      EXPECT_LT((Vec2(h.box.centre().x(), h.box.centre().y()) - Vec2(100, -40)).norm(), 1e-6);
    }
  }
  const Mat3 R = hyps[0].box.T_world_box.linear();
  EXPECT_NEAR(std::abs(R.col(0).dot(f.u)), 1.0, 1e-9);  // the tray's 300 mm axis along u
  EXPECT_NEAR(std::abs(R.col(2).z()), 1.0, 1e-9);       // standing on its base
}

TEST(BoxHypothesis, APartlyHiddenFaceRegionGivesTheFaceFlushWithEitherEnd) {
  // 300 x 140: a tray top whose far 60 mm lie in a shadow; the face is flush with one end or the
  // other of the region's short extent.
  const FaceRegion f = region(Vec2(300, 140), 0.0);
  std::vector<double> offsets;
  for (const RegionHypothesis& h : hypotheses_from_region(f, two_models(), {}))
    if (two_models().models[static_cast<size_t>(h.model)].model.name == "tray" &&
        std::abs(h.box.T_world_box.linear().col(2).z()) > 0.99)
      offsets.push_back((h.box.centre() - f.centre).dot(f.v));
  std::sort(offsets.begin(), offsets.end());
  ASSERT_EQ(offsets.size(), 2u);
  EXPECT_NEAR(offsets[0], -30.0, 1e-6);
  EXPECT_NEAR(offsets[1], 30.0, 1e-6);
}

TEST(BoxHypothesis, AFaceRegionMatchingNoModelGivesNoHypothesis) {
  EXPECT_TRUE(hypotheses_from_region(region(Vec2(100, 60), 0.0), two_models(), {}).empty());
  EXPECT_TRUE(hypotheses_from_region(region(Vec2(520, 300), 0.0), two_models(), {}).empty());
}

}  // namespace
}  // namespace depal::algo
