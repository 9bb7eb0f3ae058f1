#pragma once
// Scoring detected vertices on a labelled real cloud (issue 3's real-data bar): the mOSD clouds
// carry a per-pixel object label (0 = no point, 1..9 = the table, 10 k .. 10 k + 9 = object k, the
// last digit telling apart disjoint visible parts of one object). A vertex "lies on a label
// boundary" when a boundary between two different objects, or between an object and the table,
// lies within radius_px of its image position: two labelled pixels of different classes (at
// least one an object) inside the disc. Pixels without a point (label 0, e.g. occlusion
// shadows) belong to no class, so a box edge seen only against its shadow does not count.

#include <cstdint>
#include <span>

#include "depal/algorithms/vertices.hpp"
#include "depal/geometry/scan.hpp"

namespace depal::sim {

/// -1 = no point (label 0), 0 = table (1..9), k >= 1 = object k (label / 10).
int mosd_class(std::uint32_t label);

/// Whether a boundary between different objects or an object and the table lies within
/// radius_px (Euclidean, pixels) of `pixel` (x = column, y = row). Needs cloud.label (one per
/// pixel); throws std::invalid_argument otherwise.
bool near_label_boundary(const OrganizedCloud& cloud, const Vec2& pixel, double radius_px);

struct LabelBoundaryScore {
  int vertices = 0;  ///< vertices scored
  int near = 0;      ///< of them within radius_px of a label boundary
  double fraction() const { return vertices > 0 ? double(near) / vertices : 0.0; }
};

/// Scores every vertex's image position (SceneVertex::pixel). Throws like near_label_boundary.
LabelBoundaryScore score_vertices_on_labels(const OrganizedCloud& cloud,
                                            std::span<const algo::SceneVertex> vertices,
                                            double radius_px = 3.0);

}  // namespace depal::sim
