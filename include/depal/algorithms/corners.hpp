#pragma once
// Convex 90-degree box corners from a segmented scan line (paper 001, section 2.3). Pure
// computation: no I/O.
//
// A corner is reported between two consecutive segments when: the crease strength is within
// right_angle_tolerance_deg of 90 deg, the two meet (paper: jump strength at most max_jump_mm, a
// crease and not a step; robust: the facing segment ends are close), the corner is convex (the box
// lies between its two sides: each side's far end lies behind the other side's line, normals facing
// the sensor) and both sides are seen over at least min_side_mm from the corner (robust: along the
// local side fits). Frame: that of the points (the scanner frame for layer scans), mm.

#include <array>
#include <vector>

#include "depal/algorithms/scan_line.hpp"

namespace depal::algo {

struct CornerConfig {
  /// kPaper: the corner is the edge position of eq. (3)/(4) (midpoint of the two edge points);
  /// kRobust: the intersection of the two fitted lines, which must lie near both segments' ends.
  SegmentationMethod method = SegmentationMethod::kRobust;
  double min_side_mm = 60.0;                ///< both sides seen over at least this length
  double right_angle_tolerance_deg = 10.0;  ///< |crease - 90 deg| at most this
  /// kPaper: jump strength at most this (mm): 2 (R + E) of the LMS200.
  double max_jump_mm = 30.0;
  /// kRobust: the segments' facing ends at most this far apart, and the line intersection at
  /// most this far from each of them (mm).
  double max_end_gap_mm = 40.0;
  /// kRobust: each side needs at least this many points on its local line (see below): fewer
  /// than 3 cannot show that a side is a line.
  int min_side_points = 3;
  /// kRobust: 1-sigma range error of one beam (mm): random error and quantisation,
  /// sqrt(E^2 + R^2 / 12) (5.8 mm for the LMS200). Orthogonal to a side seen at incidence i it
  /// is range_sigma_mm * cos(i): small on a side seen at grazing incidence.
  double range_sigma_mm = 5.8;
  /// kRobust: each side is refitted locally: from the corner outward, points join while they
  /// lie within local_sigmas orthogonal sigmas (at least local_floor_mm) of the line through
  /// the points before them; two misses in a row on the same side of the line end the side. So a
  /// grazing side stops where the face ends (e.g. at the gap to the next box of a row) instead of
  /// averaging a row of nearly collinear faces.
  double local_sigmas = 3.0;
  double local_floor_mm = 1.5;
  /// kRobust: sides and position from a joint fit of two perpendicular lines (the box is a
  /// cuboid), each side weighted by 1 / (orthogonal variance + local_floor_mm^2);
  /// magnitude_rad still compares the two independent local fits.
  bool square_fit = true;
};

struct Corner {
  Vec2 position = Vec2::Zero();  ///< mm, frame of the points
  /// atan2 directions from the corner along each side (robust: of the joint square fit)
  std::array<double, 2> side_rad{};
  std::array<double, 2> side_length_mm{};  ///< seen length of each side from the corner
  double magnitude_rad = 0.0;              ///< angle between the two independently fitted sides
  int left_segment = 0;                    ///< segments (scan order) forming the sides
  int right_segment = 0;
  double jump_mm = 0.0;     ///< jump strength of the edge
  double crease_deg = 0.0;  ///< crease strength of the edge
};

/// Corners in scan order, written to `out` (cleared first). `points` are the segmented points.
void detect_corners(std::span<const Vec2> points, const ScanLineResult& segmentation,
                    const CornerConfig& config, std::vector<Corner>& out);
std::vector<Corner> detect_corners(std::span<const Vec2> points, const ScanLineResult& segmentation,
                                   const CornerConfig& config);

}  // namespace depal::algo
