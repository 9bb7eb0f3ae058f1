#pragma once
// Bit-for-bit comparison of two image-test results (box_evidence.hpp): speed-ups (reused
// workspaces, measurements on another thread) must not change any figure.

#include <gtest/gtest.h>

#include "depal/algorithms/box_evidence.hpp"

namespace depal::test {

inline void expect_same_evidence(const algo::BoxEvidence& a, const algo::BoxEvidence& b) {
  EXPECT_EQ(a.seeded, b.seeded);
  EXPECT_EQ(a.region_pixels, b.region_pixels);
  EXPECT_EQ(a.support, b.support);
  EXPECT_EQ(a.contradictions, b.contradictions);
  EXPECT_EQ(a.on_top, b.on_top);
  EXPECT_EQ(a.face_points, b.face_points);
  EXPECT_EQ(a.coverage, b.coverage);
  EXPECT_EQ(a.side_support, b.side_support);
  EXPECT_EQ(a.row_min, b.row_min);
  EXPECT_EQ(a.row_max, b.row_max);
  EXPECT_EQ(a.col_min, b.col_min);
  EXPECT_EQ(a.col_max, b.col_max);
  ASSERT_EQ(a.face_plane.has_value(), b.face_plane.has_value());
  if (a.face_plane) {
    EXPECT_EQ(a.face_plane->rms, b.face_plane->rms);
    EXPECT_EQ(a.face_plane->normal, b.face_plane->normal);
  }
  for (size_t sd = 0; sd < 4; ++sd) EXPECT_EQ(a.side_points[sd], b.side_points[sd]) << sd;
}

}  // namespace depal::test
