#include <gtest/gtest.h>

#include <cmath>

#include "depal/algorithms/box_evidence.hpp"

namespace depal::algo {
namespace {

// A 2 mm grid cloud (z up): a 100 x 60 mm face at z = 50 centred at the origin, the floor at
// z = -130 around it.
OrganizedCloud face_on_floor() {
  OrganizedCloud c;
  c.width = 151;
  c.height = 121;
  c.points_mm.resize(static_cast<size_t>(c.width * c.height));
  for (int r = 0; r < c.height; ++r)
    for (int col = 0; col < c.width; ++col) {
      const double x = -150.0 + 2.0 * col + 0.5, y = -120.0 + 2.0 * r + 0.5;
      const bool on = std::abs(x) <= 50.0 && std::abs(y) <= 30.0;
      c.at(r, col) = Vec3(x, y, on ? 50.0 : -130.0);
    }
  return c;
}

// Evidence whose region covers the face's pixels.
BoxEvidence region_of_face() {
  BoxEvidence ev;
  ev.row_min = 45;
  ev.row_max = 75;
  ev.col_min = 50;
  ev.col_max = 100;
  return ev;
}

FaceFrame face(double half_u, double half_v, const Vec3& centre) {
  OrientedBox b;
  b.size_mm = Vec3(2 * half_u, 2 * half_v, 180);
  b.T_world_box.translation() = centre - Vec3(0, 0, 90);
  return face_frame(b, 5);
}

TEST(BoxEvidence, SideProfilesShowTheSupportOneBoxHeightBelow) {
  const FaceFrame ff = face(50, 30, Vec3(0, 0, 50));
  const auto prof = side_profiles(face_on_floor(), ff, region_of_face(), 10.0, 40.0, 30);
  for (int sd = 0; sd < 4; ++sd) {
    ASSERT_FALSE(prof[static_cast<size_t>(sd)].empty()) << sd;
    for (const Vec2& q : prof[static_cast<size_t>(sd)]) {
      EXPECT_GE(q.x(), -10.0);
      EXPECT_LE(q.x(), 40.0);
      // Inside the face: on its plane; outside: the floor 180 below.
      EXPECT_NEAR(q.y(), q.x() <= 0.0 ? 0.0 : 180.0, 1e-9) << sd << " " << q.x();
    }
  }
}

TEST(BoxEvidence, FaceEdgesFindWhereTheFaceEnds) {
  // A hypothesis 10 mm too narrow along u and 6 mm too wide along v: the face continues 10 mm
  // beyond the u sides and ends 6 mm inside the v sides.
  const FaceFrame ff = face(40, 36, Vec3(0, 0, 50));
  const auto prof = side_profiles(face_on_floor(), ff, region_of_face(), 30.0, 30.0, 30);
  const auto e = face_edges(prof, 2.0, 15.0);
  for (int sd = 0; sd < 4; ++sd) ASSERT_TRUE(e[static_cast<size_t>(sd)].has_value()) << sd;
  EXPECT_NEAR(*e[0], 10.0, 2.0);
  EXPECT_NEAR(*e[1], 10.0, 2.0);
  EXPECT_NEAR(*e[2], -6.0, 2.0);
  EXPECT_NEAR(*e[3], -6.0, 2.0);
  // A face that never ends within the profile has no edge.
  const std::vector<std::vector<Vec2>> flat{{Vec2(-5, 0.5), Vec2(0, -1), Vec2(5, 2)}};
  EXPECT_FALSE(face_edges(flat, 2.0, 15.0)[0].has_value());
}

}  // namespace
}  // namespace depal::algo
