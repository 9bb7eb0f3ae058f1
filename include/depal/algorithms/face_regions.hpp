#pragma once
// Planar face regions of a range image: a second source of box hypotheses beside the paper's
// vertices (for faces whose edges did not become lines or whose lines met in no vertex). The
// valid pixels that are not edge pixels are grown into 4-connected regions (neighbours join when
// their heights differ by little), each region is fitted with a plane and, when the plane faces
// up, measured in its plane: the minimum-area rectangle around its points (rotating calipers on
// the convex hull) gives the face's centre, axes and extent.

#include <vector>

#include "depal/algorithms/range_edges.hpp"
#include "depal/geometry/fit.hpp"

namespace depal::algo {

struct FaceRegionConfig {
  double max_step_mm = 15.0;  ///< 4-neighbours join when their heights (z) differ by at most this
  int min_pixels = 80;        ///< smaller regions are not measured
  double max_tilt_deg =
      30.0;  ///< plane normal vs up (z); steeper regions are not faces seen from above
  double max_plane_rms_mm = 8.0;
  /// Points farther than this many rms (and at least outlier_floor_mm) from the first plane are
  /// dropped before the plane is fitted again and the rectangle measured (mixed pixels).
  double outlier_rms = 3.0;
  double outlier_floor_mm = 10.0;
  /// Two threads: the neighbour links over the two halves of the rows, then the regions'
  /// measurements (the result is the same).
  bool parallel = true;
};

/// One planar region, detection frame (z up), mm.
struct FaceRegion {
  int pixels = 0;                  ///< pixels in the region (before outliers are dropped)
  Plane plane;                     ///< normal pointing up
  Vec3 centre = Vec3::Zero();      ///< centre of the minimum-area rectangle, on the plane
  Vec3 u = Vec3::UnitX();          ///< in-plane axis along the rectangle's longer side
  Vec3 v = Vec3::UnitY();          ///< in-plane axis along the shorter side (u x v = normal)
  Vec2 size_mm = Vec2::Zero();     ///< extent along u (>= extent along v) and v
  Vec2 seed_pixel = Vec2::Zero();  ///< (col, row) of the region pixel nearest the centre
};

struct FaceRegionResult {
  std::vector<FaceRegion> regions;
  int components = 0;  ///< connected regions of at least min_pixels
  double time_us = 0.0;
};

/// `cloud` (z up) and `edges` must have the same size; throws std::invalid_argument otherwise.
FaceRegionResult find_face_regions(const OrganizedCloud& cloud, const EdgeMap& edges,
                                   const FaceRegionConfig& config);

}  // namespace depal::algo
