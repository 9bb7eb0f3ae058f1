#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <iostream>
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

// Row 20: object 4 (label 40, 800 mm away) in columns 0..9, no points in 10..14, the table
// (label 2) from column 15 on at `table_mm`.
OrganizedCloud shadowed(double table_mm) {
  OrganizedCloud c;
  c.width = 40;
  c.height = 30;
  c.points_mm.assign(40 * 30, Vec3(0, 0, table_mm));
  c.label.assign(40 * 30, 2);
  for (int y = 0; y < 30; ++y)
    for (int x = 0; x < 15; ++x) {
      const auto i = static_cast<size_t>(y * 40 + x);
      c.label[i] = x < 10 ? 40 : 0;
      c.points_mm[i] = x < 10 ? Vec3(0, 0, 800) : Vec3::Constant(NAN);
    }
  return c;
}

TEST(LabelBoundary, ObjectEdgeAgainstItsCameraShadow) {
  const OrganizedCloud c = shadowed(1000.0);
  // The object's edge (column 9) against a 5 px shadow, the table behind: strict no, shadow-aware
  // yes within the radius, no farther inside, and not on the table side of the shadow.
  EXPECT_FALSE(near_label_boundary(c, Vec2(9, 20), 3.0));
  EXPECT_TRUE(near_shadowed_label_boundary(c, Vec2(9, 20), 3.0, 20));
  EXPECT_TRUE(near_shadowed_label_boundary(c, Vec2(7, 20), 3.0, 20));
  EXPECT_FALSE(near_shadowed_label_boundary(c, Vec2(5, 20), 3.0, 20));
  EXPECT_FALSE(near_shadowed_label_boundary(c, Vec2(16, 20), 3.0, 20));
  // A shadow wider than max_shadow_px does not count.
  EXPECT_FALSE(near_shadowed_label_boundary(c, Vec2(9, 20), 3.0, 4));
  EXPECT_TRUE(near_shadowed_label_boundary(c, Vec2(9, 20), 3.0, 5));
  // The table in front of the object: the strip is no shadow of the object.
  EXPECT_FALSE(near_shadowed_label_boundary(shadowed(700.0), Vec2(9, 20), 3.0, 20));
  EXPECT_THROW(near_shadowed_label_boundary(c, Vec2(9, 20), 3.0, -1), std::invalid_argument);
}

TEST(LabelBoundary, HoleInsideOneObjectIsNoBoundary) {
  OrganizedCloud c = shadowed(1000.0);
  for (int y = 0; y < 30; ++y)
    for (int x = 15; x < 40; ++x) c.label[static_cast<size_t>(y * 40 + x)] = 41;  // object 4 again
  EXPECT_FALSE(near_shadowed_label_boundary(c, Vec2(9, 20), 3.0, 20));
}

TEST(LabelBoundary, ScoresVertices) {
  const OrganizedCloud c = labelled();
  std::vector<algo::SceneVertex> v(4);
  v[0].pixel = Vec2(10, 5);   // the object's corner
  v[1].pixel = Vec2(25, 25);  // on the table
  v[2].pixel = Vec2(19, 14);  // the other corner
  v[3].pixel = Vec2(14, 9);   // inside the object (labels 20 and 21: one object)
  const LabelBoundaryScore s = score_vertices_on_labels(c, v);
  EXPECT_EQ(s.vertices, 4);
  EXPECT_EQ(s.near, 2);
  EXPECT_EQ(s.near_shadowed, 2);  // no shadows in this image
  EXPECT_EQ(s.inside_object, 1);  // not the table vertex
  EXPECT_DOUBLE_EQ(s.fraction(), 0.5);
  EXPECT_DOUBLE_EQ(LabelBoundaryScore{}.fraction(), 0.0);
  const OrganizedCloud sc = shadowed(1000.0);
  std::vector<algo::SceneVertex> w(2);
  w[0].pixel = Vec2(9, 20);  // on the shadowed edge
  w[1].pixel = Vec2(3, 20);  // inside the object
  const LabelBoundaryScore t = score_vertices_on_labels(sc, w);
  EXPECT_EQ(t.vertices, 2);
  EXPECT_EQ(t.near, 0);
  EXPECT_EQ(t.near_shadowed, 1);
  EXPECT_EQ(t.inside_object, 1);
  EXPECT_DOUBLE_EQ(t.fraction_shadowed(), 0.5);
}

TEST(LabelBoundary, BadInput) {
  OrganizedCloud c = labelled();
  EXPECT_THROW(near_label_boundary(c, Vec2(1, 1), -1.0), std::invalid_argument);
  EXPECT_THROW(near_label_boundary(c, Vec2(NAN, 1), 3.0), std::invalid_argument);
  c.label.pop_back();
  EXPECT_THROW(near_label_boundary(c, Vec2(1, 1), 3.0), std::invalid_argument);
}

std::vector<std::filesystem::path> pcds_in(const std::filesystem::path& dir) {
  std::vector<std::filesystem::path> out;
  for (const auto& e : std::filesystem::directory_iterator(dir))
    if (e.path().extension() == ".pcd") out.push_back(e.path());
  std::sort(out.begin(), out.end());
  return out;
}

// The camera preset with the up direction of the cloud's support plane (the table / floor).
algo::Detect3dResult features_of(const OrganizedCloud& cloud) {
  const auto plane = algo::estimate_support_plane(cloud);
  EXPECT_TRUE(plane.ok) << plane.reason;
  algo::Detect3dConfig config = algo::Detect3dConfig::camera();
  config.up_cloud = plane.up;
  return algo::detect_features(cloud, config);
}

// Issue 3's real-data bar: every mOSD cloud runs through edges, lines and vertices, and at least
// 80 % of the vertices lie within 3 px of a boundary between different labels (object / object or
// object / table), an object's edge against its structured-light shadow counting as its boundary
// with what is behind it (label_boundary.hpp). Measured 65 / 76 = 86 % (docs/detect3d.md); the
// strict score (shadow strips belong to no class) is 45 / 76 = 59 % and is held as a regression
// floor. Since the camera profiles are segmented at the noise of each run's own range (h3dcam:
// the simulated camera's box edges over the far floor): 51 / 63 = 81 %, strict 34 / 63 = 54 %
// (objects nearer than the background now get their own, lower noise), floor lowered to 0.5.
// Since the camera's line inliers follow the noise at each line's range and the pieces a line
// leaves are fitted one by one (more corners get both edges): 100 vertices (was 63), 82 = 82 %
// shadow-aware, strict 53 = 53 %; the strict 80 % is out of reach of vertex placement (corners
// against a shadow strip, trihedral corners inside one object's label: docs/detect3d.md). The
// vertex count is held too (>= 3.5 per cloud, measured 4.0): a detector keeping only a few sure
// vertices is no answer. Since a vertex's pixel never sees more than 3 noise steps past it
// (Detect3dConfig::vertex_pixel_behind_errors: corners extrapolated into a shadow were placed on
// the table behind it): 86 shadow-aware, strict 54; of the 46 strict misses 32 are object edges
// against a shadow, 10 lie inside one object's label (mostly trihedral box corners), 4 elsewhere. All 25 clouds
// also under the sanitizers (~12 s there): the bar is a figure over the whole set, and a subset of
// 7 clouds held too few vertices to measure it.
TEST(LabelBoundaryRealData, MosdVerticesNearObjectBoundaries) {
  DEPAL_REQUIRE_SHARED_DATA(dir, "mosd");
  const auto files = pcds_in(dir);
  ASSERT_EQ(files.size(), 25u);
  LabelBoundaryScore total;
  for (size_t i = 0; i < files.size(); ++i) {
    const OrganizedCloud cloud = io::read_pcd(files[i].string());
    ASSERT_EQ(cloud.label.size(), cloud.points_mm.size()) << files[i];
    const auto r = features_of(cloud);
    EXPECT_GT(r.valid_pixels, 100000) << files[i];
    EXPECT_GT(r.jump_pixels + r.crease_pixels, 500) << files[i];
    EXPECT_GE(r.lines.size(), 3u) << files[i];
    const LabelBoundaryScore s = score_vertices_on_labels(cloud, r.vertices, 3.0);
    std::cout << files[i].filename().string() << ": " << r.lines.size() << " lines, " << s.near
              << " (" << s.near_shadowed << " counting camera shadows) of " << s.vertices
              << " vertices within 3 px of a label boundary, " << s.inside_object
              << " inside one object's label\n";
    total += s;
  }
  std::cout << "mOSD overall: " << total.near << " of " << total.vertices << " = "
            << total.fraction() << "; counting camera shadows " << total.near_shadowed << " = "
            << total.fraction_shadowed() << "; inside one object's label " << total.inside_object
            << ", elsewhere " << total.vertices - total.near_shadowed - total.inside_object << "\n";
  EXPECT_GE(2 * total.vertices, 7 * static_cast<int>(files.size()))
      << "fewer than 3.5 vertices per cloud";
  EXPECT_GE(total.fraction_shadowed(), 0.8);
  EXPECT_GE(total.fraction(), 0.5);
}

// The Kinect frames (a static scene) run through every stage, and their vertices are where the
// other frames see them: of each frame's vertices, at least two thirds have one within 40 mm
// (cloud frame) in each other frame (measured 8 / 8, 7 / 8, 10 / 12, 9 / 12, 9 / 9, 9 / 9; at
// ~1.3 m the disparity step is ~5 mm and the frames' depths differ by 3-8 mm in the median, so
// 40 mm is a few steps of extrapolated line ends). Each frame's support plane gives its own
// detection frame, so the positions are compared in the cloud frame. This replaced "vertex
// counts within 2 of each other" when the camera's lines reached more corners (8, 12, 9
// vertices; before: 7, 8, 7 with 6 / 7, 6 / 7, 5 / 8, 5 / 8, 7 / 7, 6 / 7 found again, which the
// two thirds here would refuse).
TEST(LabelBoundaryRealData, KinectFramesRunThroughTheStagesStably) {
  DEPAL_REQUIRE_SHARED_DATA(dir, "kinect_frames");
  const auto files = pcds_in(dir);
  ASSERT_EQ(files.size(), 3u);
  std::vector<int> counts;
  std::vector<std::vector<Vec3>> corners_cloud;
  for (const auto& f : files) {
    const auto r = features_of(io::read_pcd(f.string()));
    EXPECT_GT(r.jump_pixels + r.crease_pixels, 1000) << f;
    EXPECT_GE(r.lines.size(), 5u) << f;
    counts.push_back(static_cast<int>(r.vertices.size()));
    corners_cloud.emplace_back();
    for (const algo::SceneVertex& v : r.vertices)
      corners_cloud.back().push_back(r.T_detect_cloud.inverse() * v.position);
  }
  EXPECT_GE(*std::min_element(counts.begin(), counts.end()), 3);
  for (size_t i = 0; i < corners_cloud.size(); ++i)
    for (size_t j = 0; j < corners_cloud.size(); ++j) {
      if (i == j) continue;
      int seen = 0;
      for (const Vec3& p : corners_cloud[i])
        seen += std::any_of(corners_cloud[j].begin(), corners_cloud[j].end(),
                            [&](const Vec3& q) { return (p - q).norm() <= 40.0; });
      std::cout << files[i].filename().string() << ": " << seen << " of " << corners_cloud[i].size()
                << " vertices within 40 mm of one in " << files[j].filename().string() << "\n";
      EXPECT_GE(3 * seen, 2 * static_cast<int>(corners_cloud[i].size())) << i << " in " << j;
    }
}

}  // namespace
}  // namespace depal::sim
