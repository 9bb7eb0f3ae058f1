#pragma once
// From edge pixels to 3D line segments (paper 000, section 2.3): connected components of the
// edge map (8-connected, or linked over small gaps) give a coarse grouping; within each component
// the robust two-stage 3D fit (robust_line.hpp) extracts lines one after the other (an L-shaped
// component at a box corner yields its two arms), each kept as the longest gap-free run of its
// inliers. Every line also carries the least-squares 2D line of its pixels in the image (for
// overlays and pixel lookups).

#include <vector>

#include "depal/algorithms/range_edges.hpp"
#include "depal/algorithms/robust_line.hpp"

namespace depal::algo {

struct EdgeLineConfig {
  RobustLineConfig robust;
  int min_component_pixels = 8;  ///< smaller components are noise
  /// Edge pixels within this many pixels (Chebyshev) join one component; 1 = 8-connectivity.
  /// Larger values bridge the dotted edges of noisy camera images.
  int link_radius_px = 1;
  int min_line_pixels = 8;      ///< fewer supporting pixels: no line
  double min_length_mm = 50.0;  ///< shorter segments are not kept
  double max_gap_mm = 40.0;     ///< a run of inliers along the line breaks at larger gaps
  int max_lines_per_component = 12;
  /// After each line, the pixels left of the piece it came from are split into their connected
  /// pieces (link_radius_px), fitted one by one. Removing a box outline's long edge leaves its
  /// short edges (a top face's sides seen end-on) as separate pieces; fitted together, pairs
  /// across them give the direction of neither, and the corner gets no second line.
  bool split_pieces = false;
  /// Collinear pieces (of one edge broken by missed pixels) are merged when their directions
  /// differ by less than merge_angle_deg, each one's ends lie within merge_distance_mm of the
  /// other's line and the gap between them is below merge_gap_mm.
  double merge_angle_deg = 4.0;
  double merge_distance_mm = 12.0;
  double merge_gap_mm = 15.0;
  /// Depth cameras: an edge's pixels scatter about its 3D line by about the depth noise, which
  /// grows with range^2 (a Kinect: ~3 mm at 0.7 m, ~19 mm at 2 m). A fixed robust.inlier_mm
  /// sized for the far range makes a line near the camera take the pixels of every edge meeting
  /// it within that distance: up to ~11 px of each perpendicular edge at a corner, which then
  /// lacks the pixels for a line of its own, and the corner gives no vertex. > 0: each line's
  /// inliers are the pixels within min(robust.inlier_mm, inlier_errors * (noise_mm +
  /// noise_per_m2 * r^2)) of it, r = the distance (m) of its inliers' centroid from the ray
  /// origin (`rays`). detect_features fills noise_mm, noise_per_m2 and rays from its edge config.
  /// 0 = off (line scanners: constant noise).
  double inlier_errors = 0.0;
  double noise_mm = 0.0;      ///< depth noise (quantisation step + 1-sigma error) at range 0, mm
  double noise_per_m2 = 0.0;  ///< its growth with the squared range, mm per m^2
  SensorRays rays;            ///< the sensor's rays (same frame as the cloud)
};

struct EdgeLine {
  Line3 line;                 ///< 3D line (cloud frame, mm), unit direction start -> end
  Vec3 start = Vec3::Zero();  ///< extreme supporting points projected onto the line
  Vec3 end = Vec3::Zero();
  Line2 image_line;  ///< least-squares line of the pixels, image coords (x = col, y = row)
  Vec2 image_start = Vec2::Zero();  ///< pixel coords of start / end (projected onto image_line)
  Vec2 image_end = Vec2::Zero();
  int support = 0;          ///< supporting edge pixels
  int component = 0;        ///< index of the connected component it came from (first piece)
  std::vector<int> pixels;  ///< the supporting pixels (row-major indices)
  double length_mm() const { return (end - start).norm(); }
};

struct EdgeLineResult {
  std::vector<EdgeLine> lines;
  std::vector<int> component;  ///< per pixel: component index, -1 = no edge pixel
  int components = 0;          ///< connected components
  int small_components = 0;    ///< components below min_component_pixels
  int unused_pixels = 0;       ///< edge pixels of large components that joined no line
  int merged = 0;              ///< collinear pieces merged into others
  double components_us = 0.0;
  double fit_us = 0.0;
};

/// `cloud` and `edges` must have the same size. Throws std::invalid_argument otherwise.
EdgeLineResult extract_edge_lines(const OrganizedCloud& cloud, const EdgeMap& edges,
                                  const EdgeLineConfig& config);

}  // namespace depal::algo
