#pragma once
// The robust two-stage 3D line fit of paper 000 (section 2.3), after the one-dimensional
// accumulation of the dynamic generalized Hough transform: (1) the direction d from three 1D
// accumulators of the components of normalised difference vectors of point pairs, (2) a point p
// on the line from three 1D accumulators of the components of the points' offsets from the line
// through the origin along d. Each accumulator is searched among the samples that fell into the
// peak of the previous one, so that the peaks of two different lines never mix component-wise.
// The inliers of the accumulated line are finally refitted by least squares.

#include <optional>
#include <span>
#include <vector>

#include "depal/geometry/fit.hpp"

namespace depal::algo {

struct RobustLineConfig {
  int max_pairs = 400;                 ///< point pairs sampled for the direction accumulators
  double min_pair_distance_mm = 40.0;  ///< shorter pairs give too noisy directions
  /// > 0: longer pairs are not sampled either (up to 16 x max_pairs attempts instead of 4 x).
  /// In a component holding several edges (a box outline) a pair of points on two parallel
  /// sides gives the direction across them; local pairs mostly lie on one edge. 0 = any pair
  /// (the paper).
  double max_pair_distance_mm = 0.0;
  int direction_bins = 100;      ///< bins per direction component over [-1, 1]
  double position_bin_mm = 3.0;  ///< bin width of the position accumulators
  double inlier_mm = 15.0;       ///< inlier distance for the final least-squares refit
};

struct RobustLineFit {
  Line3 line;                ///< least-squares refit of the inliers (unit direction)
  Line3 accumulated;         ///< the accumulators' line before the refit
  std::vector<int> inliers;  ///< indices of points within inlier_mm of `line`, ascending
  int pairs = 0;             ///< pairs that entered the direction accumulators
};

/// Scratch buffers reused across fits (no allocation once grown); not shared between threads.
struct RobustLineWorkspace {
  std::vector<Vec3> samples;        ///< pair directions, then point offsets
  std::vector<int> keep, hist;      ///< accumulator state
  std::vector<Vec3> inlier_points;  ///< for the least-squares refit
};

/// Fits one line; nullopt when fewer than 2 inliers remain or no pair is long enough.
/// Deterministic (the pair sampling is seeded by the point count).
std::optional<RobustLineFit> robust_fit_line3(std::span<const Vec3> points,
                                              const RobustLineConfig& config);
std::optional<RobustLineFit> robust_fit_line3(std::span<const Vec3> points,
                                              const RobustLineConfig& config,
                                              RobustLineWorkspace& workspace);

}  // namespace depal::algo
