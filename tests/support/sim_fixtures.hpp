#pragma once
// Small builders and comparisons shared by the simulation tests.

#include <gtest/gtest.h>

#include <string>

#include "depal/geometry/scan.hpp"
#include "depal/sim/scene.hpp"

namespace depal::test {

/// A present scene box with the given centre, full size and orientation (world frame, mm).
inline sim::SceneBox scene_box(const Vec3& centre, const Vec3& size,
                               const Mat3& R = Mat3::Identity(),
                               const std::string& model = std::string()) {
  sim::SceneBox b;
  b.box.size_mm = size;
  b.box.T_world_box.linear() = R;
  b.box.T_world_box.translation() = centre;
  b.model = model;
  return b;
}

/// Asserts that two clouds have the same size, the same valid pixels and bit-identical points.
inline void expect_identical_clouds(const OrganizedCloud& a, const OrganizedCloud& b) {
  ASSERT_EQ(a.width, b.width);
  ASSERT_EQ(a.height, b.height);
  for (size_t i = 0; i < a.points_mm.size(); ++i) {
    ASSERT_EQ(OrganizedCloud::valid(a.points_mm[i]), OrganizedCloud::valid(b.points_mm[i])) << i;
    if (OrganizedCloud::valid(a.points_mm[i])) {
      ASSERT_EQ(a.points_mm[i], b.points_mm[i]) << i;
    }
  }
  EXPECT_EQ(a.label, b.label);
}

/// Pixels whose validity or point differs between two clouds of the same size.
inline int differing_pixels(const OrganizedCloud& a, const OrganizedCloud& b) {
  int n = 0;
  for (size_t i = 0; i < a.points_mm.size(); ++i) {
    const bool va = OrganizedCloud::valid(a.points_mm[i]),
               vb = OrganizedCloud::valid(b.points_mm[i]);
    n += va != vb || (va && a.points_mm[i] != b.points_mm[i]);
  }
  return n;
}

}  // namespace depal::test
