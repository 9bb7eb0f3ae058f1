#pragma once
// The model database of paper 000 (section 2.4): for every box model its local feature sets
// (LFS: a vertex and the two edge directions joining there, ordered so that dir1 x dir2 points
// along the vertex's third edge), all LFSs sorted by the area of their face (largest first, as the
// plane-fit verification requires), and the feature sphere (unit directions of the 8 vertices).
// Model frame: origin at the box centre, axes along the box edges (x = size_mm.x(), ...).

#include <array>
#include <span>
#include <vector>

#include "depal/algorithms/box_model.hpp"

namespace depal::algo {

struct LocalFeatureSet {
  int model = 0;                     ///< index into ModelDatabase::models
  int corner = 0;                    ///< 0..7, bit k set = +half along axis k
  Vec3 vertex_mm = Vec3::Zero();     ///< V_M, model frame
  Vec3 dir1 = Vec3::UnitX();         ///< V_M^1, unit, model frame
  Vec3 dir2 = Vec3::UnitY();         ///< V_M^2
  int face_axis = 2;                 ///< axis of the face normal (the face spanned by dir1, dir2)
  Vec2 face_size_mm = Vec2::Zero();  ///< edge lengths along dir1 and dir2
  double face_area_mm2 = 0.0;
};

struct ModelEntry {
  BoxModel model;
  std::array<Vec3, 8> corners;  ///< model frame, index as LocalFeatureSet::corner
  std::array<Vec3, 8> sphere;   ///< feature sphere: corners normalised
  double diagonal_mm = 0.0;
};

struct ModelDatabase {
  std::vector<ModelEntry> models;
  std::vector<LocalFeatureSet> lfs;  ///< all models' LFSs, face area descending
  double largest_diagonal_mm = 0.0;

  /// Feature-sphere lookup: the corner whose direction is within acos(cos_min) of the unit
  /// direction dir_model, or -1.
  int sphere_match(int model, const Vec3& dir_model, double cos_min) const;
};

/// Throws std::invalid_argument for an empty list, a non-finite or non-positive size, or a
/// duplicate name.
ModelDatabase build_model_database(std::span<const BoxModel> models);

/// Corners that share an edge of the box (differ in exactly one axis).
inline bool share_edge(int corner_a, int corner_b) {
  const int x = corner_a ^ corner_b;
  return x == 1 || x == 2 || x == 4;
}

}  // namespace depal::algo
