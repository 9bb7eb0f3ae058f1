#pragma once
// Scoring detected vertices on a labelled real cloud (issue 3's real-data bar): the mOSD clouds
// carry a per-pixel object label (0 = no point, 1..9 = the table, 10 k .. 10 k + 9 = object k, the
// last digit telling apart disjoint visible parts of one object). A vertex "lies on a label
// boundary" when a boundary between two different objects, or between an object and the table,
// lies within radius_px of its image position: two labelled pixels of different classes (at
// least one an object) inside the disc. Pixels without a point (label 0) belong to no class.
//
// Structured-light cameras (Kinect, Xtion: mOSD) leave a strip without points beside the
// silhouette of every object: the part of the surface behind it that the camera sees but the
// projector, offset along the image rows (the baseline), does not light. That strip is the
// farther surface, so the object / background boundary lies at the near object's edge, not
// across the strip. The "shadow-aware" score also counts an object pixel inside the disc whose
// row continues, after at most max_shadow_px pixels without a point, with a pixel of another
// class that is farther from the camera (the cloud must be in the camera frame, centre at the
// origin, as the mOSD clouds are). Holes inside one object (no-point runs with the same class on
// both sides) and runs with the object behind do not count.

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

/// near_label_boundary, or an object's edge against a structured-light shadow of at most
/// max_shadow_px pixels (along the row) within radius_px (see the top of this header). Throws
/// like near_label_boundary, and for max_shadow_px < 0.
bool near_shadowed_label_boundary(const OrganizedCloud& cloud, const Vec2& pixel, double radius_px,
                                  int max_shadow_px);

/// Widest shadow counted by default (pixels): a Kinect / Xtion (baseline ~75 mm, focal length
/// ~525 px) casts b f (1 / z_near - 1 / z_far) pixels, ~10 px for a box 0.2 m in front of a
/// table 1 m away; 20 px covers objects up to ~0.35 m in front of what is behind them at 1 m.
inline constexpr int kDefaultMaxShadowPx = 20;

struct LabelBoundaryScore {
  int vertices = 0;       ///< vertices scored
  int near = 0;           ///< of them within radius_px of a label boundary
  int near_shadowed = 0;  ///< within radius_px of a label boundary or a shadowed object edge
  /// Neither, and every labelled pixel within radius_px belongs to one object: a vertex inside
  /// that object's label (a box's trihedral corner between three of its own faces, which no
  /// label boundary marks, or a spurious vertex). The rest (vertices - near_shadowed -
  /// inside_object) lie on the table or where no pixel within radius_px is labelled.
  int inside_object = 0;
  double fraction() const { return vertices > 0 ? double(near) / vertices : 0.0; }
  double fraction_shadowed() const { return vertices > 0 ? double(near_shadowed) / vertices : 0.0; }
  LabelBoundaryScore& operator+=(const LabelBoundaryScore& o) {
    vertices += o.vertices;
    near += o.near;
    near_shadowed += o.near_shadowed;
    inside_object += o.inside_object;
    return *this;
  }
};

/// Scores every vertex's image position (SceneVertex::pixel) both ways and counts the vertices
/// inside one object's label. Throws like
/// near_shadowed_label_boundary.
LabelBoundaryScore score_vertices_on_labels(const OrganizedCloud& cloud,
                                            std::span<const algo::SceneVertex> vertices,
                                            double radius_px = 3.0,
                                            int max_shadow_px = kDefaultMaxShadowPx);

}  // namespace depal::sim
