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

TEST(BoxHypothesis, ARegionTwoFacesLongAlongTheSweepGivesTheirEndFaces) {
  // 596 x 190 along x (the sweep): two tray tops (300 x 200) 0-10 mm apart, measured inside
  // their sides; the end faces flush with the region's ends, the gap at half a line step. The
  // same region turned 45 deg to the sweep gives no split.
  const FaceRegion f = region(Vec2(596, 190), 0.0);
  const auto pairs = split_pair_hypotheses(f, two_models(), {}, Vec3::UnitX(), 10.0);
  const auto tray = std::find_if(pairs.begin(), pairs.end(), [](const SplitPairHypothesis& h) {
    return two_models().models[static_cast<size_t>(h.model)].model.name == "tray" &&
           h.length_mm == 300.0 && std::abs(h.box[0].T_world_box.linear().col(2).z()) > 0.99;
  });
  ASSERT_NE(tray, pairs.end());
  EXPECT_EQ(tray->faces, 2);
  EXPECT_NEAR(tray->along.dot(Vec3::UnitX()), 1.0, 1e-9);
  EXPECT_NEAR((tray->box[0].centre() - f.centre).dot(f.u), -152.5, 1e-6);
  EXPECT_NEAR((tray->box[1].centre() - f.centre).dot(f.u), 152.5, 1e-6);
  for (const OrientedBox& b : tray->box) EXPECT_NEAR(b.centre().z(), 240.0, 1e-6);
  EXPECT_TRUE(
      split_pair_hypotheses(region(Vec2(596, 190), kPi / 4), two_models(), {}, Vec3::UnitX(), 10.0)
          .empty());
  // 520 long: not two tray tops (four trays on their 200 x 120 ends would fit).
  for (const SplitPairHypothesis& h :
       split_pair_hypotheses(region(Vec2(520, 190), 0.0), two_models(), {}, Vec3::UnitX(), 10.0))
    EXPECT_NE(h.length_mm, 300.0);
}

TEST(BoxHypothesis, TheOuterSidesOfASplitPairLieWhereTheHiddenGapLeavesThem) {
  // Lines 10 mm apart: each outer side 0-10 mm beyond its last row (a, b), each gap 0-10 mm.
  // Rows spanning 585 mm for two 300 mm faces: a + b in [15, 25), so a in [5, 10): 7.5. Rows
  // spanning 606: a + b in [0, 4): 2. Spans in between leave a anywhere in [0, 10): 5.
  EXPECT_NEAR(split_outer_offset(585.0, 300.0, 2, 10.0).value(), 7.5, 1e-9);
  EXPECT_NEAR(split_outer_offset(606.0, 300.0, 2, 10.0).value(), 2.0, 1e-9);
  EXPECT_NEAR(split_outer_offset(595.0, 300.0, 2, 10.0).value(), 5.0, 1e-9);
  // Three faces: two hidden gaps (0-20 mm together).
  EXPECT_NEAR(split_outer_offset(912.0, 300.0, 3, 10.0).value(), 4.0, 1e-9);
  // Spans the faces cannot make.
  EXPECT_FALSE(split_outer_offset(575.0, 300.0, 2, 10.0));
  EXPECT_FALSE(split_outer_offset(611.0, 300.0, 2, 10.0));
}

TEST(BoxHypothesis, ASplitRowListsEveryOtherSequenceOfFacesThatFits) {
  // Two tray tops along the sweep, 606 mm, 190 wide: a carton's 300 x 180 end agrees (same
  // length); five trays standing on their 200 x 120 ends (120 long, 300 high) are another way.
  const auto trays = split_explanations(606.0, 190.0, 300.0, 2, two_models(), {}, 10.0, 15.0);
  EXPECT_TRUE(trays.row_fits);
  EXPECT_TRUE(trays.searched);
  ASSERT_FALSE(trays.others.empty());
  for (const SplitAlternative& a : trays.others)
    EXPECT_TRUE(a.length_mm[0] != 300.0 || a.length_mm[1] != 300.0);
  EXPECT_TRUE(std::any_of(trays.others.begin(), trays.others.end(), [](const SplitAlternative& a) {
    return a.faces == 5 && a.length_mm[0] == 120.0 && a.height_mm[0] == 300.0;
  }));
  // Two carton tops 400 long, 290 wide (806 mm): two tray tops turned (200 x 300, 120 high) and
  // a carton, in either order, or one carton between two trays.
  const auto cartons = split_explanations(806.0, 290.0, 400.0, 2, two_models(), {}, 10.0, 15.0);
  EXPECT_TRUE(cartons.row_fits);
  EXPECT_TRUE(std::any_of(cartons.others.begin(), cartons.others.end(), [](const auto& a) {
    return a.length_mm[0] == 200.0 && a.height_mm[0] == 120.0 && a.length_mm[1] == 400.0;
  }));
  // Rows that do not fit two faces.
  EXPECT_FALSE(split_explanations(640.0, 190.0, 300.0, 2, two_models(), {}, 10.0, 15.0).row_fits);
}

}  // namespace
}  // namespace depal::algo
