#include <gtest/gtest.h>

#include <stdexcept>

#include "depal/algorithms/model_db.hpp"

namespace depal::algo {
namespace {

std::vector<BoxModel> two_models() {
  return {{"carton", Vec3(400, 300, 180)}, {"tray", Vec3(300, 200, 120)}};
}

TEST(ModelDb, SixLfsPerModelSortedByFaceArea) {
  const auto db = build_model_database(two_models());
  ASSERT_EQ(db.lfs.size(), 12u);
  for (size_t i = 1; i < db.lfs.size(); ++i)
    EXPECT_GE(db.lfs[i - 1].face_area_mm2, db.lfs[i].face_area_mm2);
  EXPECT_DOUBLE_EQ(db.lfs.front().face_area_mm2, 400.0 * 300.0);
  EXPECT_NEAR(db.largest_diagonal_mm, Vec3(400, 300, 180).norm(), 1e-9);
}

TEST(ModelDb, LfsVertexEdgesRunAlongTheBoxAndCrossProductAlongTheThirdEdge) {
  const auto db = build_model_database(two_models());
  for (const auto& l : db.lfs) {
    const Vec3 size = db.models[static_cast<size_t>(l.model)].model.size_mm;
    const auto& corners = db.models[static_cast<size_t>(l.model)].corners;
    EXPECT_TRUE(corners[static_cast<size_t>(l.corner)].isApprox(l.vertex_mm));
    // Walking along dir1 / dir2 by the face size reaches other corners.
    bool hit1 = false, hit2 = false, hit3 = false;
    const Vec3 third = l.dir1.cross(l.dir2);
    const double depth = size[l.face_axis];
    for (const Vec3& c : corners) {
      hit1 |= (c - (l.vertex_mm + l.face_size_mm.x() * l.dir1)).norm() < 1e-9;
      hit2 |= (c - (l.vertex_mm + l.face_size_mm.y() * l.dir2)).norm() < 1e-9;
      hit3 |= (c - (l.vertex_mm + depth * third)).norm() < 1e-9;
    }
    EXPECT_TRUE(hit1 && hit2 && hit3) << "lfs at corner " << l.corner;
    EXPECT_NEAR(l.dir1.dot(l.dir2), 0.0, 1e-12);
  }
}

TEST(ModelDb, FeatureSphereFindsEveryCornerDirection) {
  const auto db = build_model_database(two_models());
  for (int m = 0; m < 2; ++m)
    for (int c = 0; c < 8; ++c)
      EXPECT_EQ(
          db.sphere_match(
              m, db.models[static_cast<size_t>(m)].corners[static_cast<size_t>(c)].normalized(),
              std::cos(deg2rad(2.0))),
          c);
  EXPECT_EQ(db.sphere_match(0, Vec3::UnitZ(), std::cos(deg2rad(5.0))), -1);
}

TEST(ModelDb, SharedEdges) {
  EXPECT_TRUE(share_edge(0, 1));
  EXPECT_TRUE(share_edge(5, 7));
  EXPECT_FALSE(share_edge(0, 3));
  EXPECT_FALSE(share_edge(0, 7));
  EXPECT_FALSE(share_edge(2, 2));
}

TEST(ModelDb, BadModelsAreRefused) {
  EXPECT_THROW(build_model_database({}), std::invalid_argument);
  EXPECT_THROW(build_model_database(std::vector<BoxModel>{{"a", Vec3(1, 0, 1)}}),
               std::invalid_argument);
  EXPECT_THROW(build_model_database(std::vector<BoxModel>{{"a", Vec3(1, NAN, 1)}}),
               std::invalid_argument);
  EXPECT_THROW(
      build_model_database(std::vector<BoxModel>{{"a", Vec3(1, 1, 1)}, {"a", Vec3(2, 2, 2)}}),
      std::invalid_argument);
}

}  // namespace
}  // namespace depal::algo
