#include <gtest/gtest.h>

#include <filesystem>
#include <stdexcept>
#include <string>
#include <vector>

#include "depal/algorithms/detect3d.hpp"
#include "depal/algorithms/support_plane.hpp"
#include "depal/interfaces/pcd.hpp"
#include "depal/sim/label_boundary.hpp"
#include "support/shared_data.hpp"

namespace depal::sim {
namespace {

// 40 x 30 labels: table (3) everywhere, object 2 (labels 20, 21) in columns 10..19, rows 5..14,
// no points (0) in columns 30..39.
OrganizedCloud labelled() {
  OrganizedCloud c;
  c.width = 40;
  c.height = 30;
  c.points_mm.assign(40 * 30, Vec3(0, 0, 1000));
  c.label.assign(40 * 30, 3);
  for (int y = 5; y < 15; ++y)
    for (int x = 10; x < 20; ++x) c.label[static_cast<size_t>(y * 40 + x)] = x < 15 ? 20 : 21;
  for (int y = 0; y < 30; ++y)
    for (int x = 30; x < 40; ++x) c.label[static_cast<size_t>(y * 40 + x)] = 0;
  return c;
}

TEST(LabelBoundary, Classes) {
  EXPECT_EQ(mosd_class(0), -1);
  EXPECT_EQ(mosd_class(1), 0);
  EXPECT_EQ(mosd_class(9), 0);
  EXPECT_EQ(mosd_class(10), 1);
  EXPECT_EQ(mosd_class(57), 5);
}

TEST(LabelBoundary, ObjectTableBoundaryWithinTheRadius) {
  const OrganizedCloud c = labelled();
  // The object's left boundary lies between columns 9 and 10.
  EXPECT_TRUE(near_label_boundary(c, Vec2(7, 10), 3.0));    // 2.5 px away (pixel 10 in the disc)
  EXPECT_FALSE(near_label_boundary(c, Vec2(6, 10), 3.0));   // column 9 and less: table only
  EXPECT_TRUE(near_label_boundary(c, Vec2(12, 10), 3.0));   // inside, 2 px from column 9
  EXPECT_FALSE(near_label_boundary(c, Vec2(14, 10), 3.0));  // inside: 20 and 21 are one object
  EXPECT_TRUE(near_label_boundary(c, Vec2(14, 17), 3.0));   // below the bottom (rows 15..)
  EXPECT_FALSE(near_label_boundary(c, Vec2(14, 18), 3.0));
  // The diagonal counts with the Euclidean radius: corner pixel (19, 14) from (21.5, 16.5).
  EXPECT_TRUE(near_label_boundary(c, Vec2(21.5, 16.5), 3.6));
  EXPECT_FALSE(near_label_boundary(c, Vec2(21.5, 16.5), 3.5));
}

TEST(LabelBoundary, TableAgainstNoPointIsNoBoundary) {
  const OrganizedCloud c = labelled();
  EXPECT_FALSE(near_label_boundary(c, Vec2(30, 20), 3.0));
  EXPECT_FALSE(near_label_boundary(c, Vec2(-5, -5), 3.0));  // outside the image: nothing
}

TEST(LabelBoundary, ScoresVertices) {
  const OrganizedCloud c = labelled();
  std::vector<algo::SceneVertex> v(3);
  v[0].pixel = Vec2(10, 5);   // the object's corner
  v[1].pixel = Vec2(25, 25);  // on the table
  v[2].pixel = Vec2(19, 14);  // the other corner
  const LabelBoundaryScore s = score_vertices_on_labels(c, v);
  EXPECT_EQ(s.vertices, 3);
  EXPECT_EQ(s.near, 2);
  EXPECT_DOUBLE_EQ(s.fraction(), 2.0 / 3.0);
  EXPECT_DOUBLE_EQ(LabelBoundaryScore{}.fraction(), 0.0);
}

TEST(LabelBoundary, BadInput) {
  OrganizedCloud c = labelled();
  EXPECT_THROW(near_label_boundary(c, Vec2(1, 1), -1.0), std::invalid_argument);
  EXPECT_THROW(near_label_boundary(c, Vec2(NAN, 1), 3.0), std::invalid_argument);
  c.label.pop_back();
  EXPECT_THROW(near_label_boundary(c, Vec2(1, 1), 3.0), std::invalid_argument);
}

}  // namespace
}  // namespace depal::sim
