#pragma once
// 3D scene vertices from pairs of edge lines (paper 000, section 2.3): two lines that come close
// to one another and form roughly a right angle make a vertex at the midpoint of their closest
// points when one of them ends there (an L, or a T whose bar gives two vertices: the joints of
// neatly placed boxes); vertices closer than a threshold (with matching edge directions) are
// merged by averaging.

#include <array>
#include <span>
#include <vector>

#include "depal/algorithms/edge_lines.hpp"

namespace depal::algo {

struct VertexConfig {
  double max_line_distance_mm = 20.0;  ///< closest-point distance of the two lines
  double max_angle_error_deg = 15.0;   ///< |angle between the lines - 90 deg|
  /// "Ends near the corner": the corner lies within this distance (along the line) of an end.
  double max_end_gap_mm = 70.0;
  double merge_distance_mm = 25.0;  ///< vertices closer than this (and alike) are merged
  double merge_angle_deg = 20.0;    ///< merged vertices' edge directions differ by less
  /// Depth cameras: lines at a real corner pass as close as their points' noise allows, and a
  /// camera's noise falls quickly with range (range^2). > 0: the closest-point distance must
  /// also be <= line_distance_errors * (noise_mm + noise_per_m2 * r^2), r = the corner's
  /// distance (m) from its ray origin (`rays`); max_line_distance_mm stays the upper bound.
  /// detect_features fills noise_mm, noise_per_m2 and rays from its edge config
  /// (resolution + random error, RangeEdgeConfig). 0 = off (line scanners: constant noise).
  double line_distance_errors = 0.0;
  double noise_mm = 0.0;      ///< depth noise (quantisation step + 1-sigma error) at range 0, mm
  double noise_per_m2 = 0.0;  ///< its growth with the squared range, mm per m^2
  SensorRays rays;            ///< the sensor's rays (same frame as the lines)
};

/// A scene vertex (V_S, V_S^1, V_S^2) of the paper, in the cloud's frame (z up), mm.
struct SceneVertex {
  Vec3 position = Vec3::Zero();
  /// Unit edge directions pointing away from the vertex along its two edges, ordered so that
  /// dir1 x dir2 points away from the sensor (down), i.e. along the box's third edge for a face
  /// seen from above.
  Vec3 dir1 = Vec3::UnitX();
  Vec3 dir2 = Vec3::UnitY();
  double length1_mm = 0.0;  ///< observed length of the edge along dir1 (from the vertex)
  double length2_mm = 0.0;
  std::array<int, 2> lines{-1, -1};  ///< the lines (indices) of the first pair found
  Vec2 pixel = Vec2::Zero();         ///< image position (x = col, y = row)
  double angle_deg = 90.0;           ///< angle between the edges
  double line_distance_mm = 0.0;     ///< closest-point distance of the lines
  int merged = 1;                    ///< how many line-pair vertices were averaged
};

struct VertexResult {
  std::vector<SceneVertex> vertices;
  int pairs_tested = 0;
  int candidates = 0;  ///< line pairs that formed a vertex before merging
  double time_us = 0.0;
};

VertexResult detect_vertices(std::span<const EdgeLine> lines, const VertexConfig& config);

}  // namespace depal::algo
