#pragma once
// Pose hypotheses (paper 000, section 2.4.1): matching a scene vertex (V_S, V_S^1, V_S^2) to a
// model LFS (V_M, V_M^1, V_M^2) gives the rotation R minimising
//   E^2 = sum_i |R V_M^i - V_S^i|^2          (eq. 1)
// in closed form (SVD of the 3x3 correlation of the direction pairs, with the reflection fix),
// and the translation t = V_S - R V_M (eq. 2).
// Added: hypotheses from a planar face region (face_regions.hpp) whose extent in its plane
// matches a model face; they go through the same verification.

#include <span>
#include <vector>

#include "depal/algorithms/face_regions.hpp"
#include "depal/algorithms/model_db.hpp"
#include "depal/algorithms/vertices.hpp"
#include "depal/geometry/box.hpp"

namespace depal::algo {

/// The rotation minimising sum |R from_i - to_i|^2 over unit direction pairs (>= 2 pairs, not
/// all parallel); nullopt when degenerate.
std::optional<Mat3> rotation_from_directions(std::span<const Vec3> from, std::span<const Vec3> to);

struct PoseHypothesis {
  int lfs = -1;                           ///< index into ModelDatabase::lfs
  int model = -1;                         ///< index into ModelDatabase::models
  Iso3 T_scene_model = Iso3::Identity();  ///< S_M T of the paper (model frame -> cloud frame)
  double match_error = 0.0;               ///< E of eq. 1 (dimensionless)
};

/// The hypothesis of matching `vertex` to LFS `lfs_index` of `db`; nullopt when degenerate.
std::optional<PoseHypothesis> make_hypothesis(const SceneVertex& vertex, const ModelDatabase& db,
                                              int lfs_index);

struct RegionHypothesisConfig {
  /// A region's extent may fall short of the model face's by up to this (its border pixels are
  /// edge pixels, its outermost points lie inside the true sides) ...
  double max_short_mm = 45.0;
  double max_long_mm = 15.0;  ///< ... and exceed it by up to this (noise, mixed pixels)
  /// Extents shorter still, down to this fraction of the face (a face partly hidden in an
  /// occlusion shadow), give two hypotheses: the face flush with either end of the region.
  double min_partial_fraction = 0.6;
};

struct RegionHypothesis {
  int model = -1;              ///< index into ModelDatabase::models
  OrientedBox box;             ///< model frame -> cloud frame, size = the model's
  double size_error_mm = 0.0;  ///< |face size - region extent| summed over both axes
  double face_area_mm2 = 0.0;  ///< area of the model face lying in the region
  bool partial = false;        ///< the region covers only part of the face (flush with one end)
};

/// Box poses whose grasp face (the model face lying in the region's plane, normal up) matches
/// the region's extent, every model and face; whole faces before partial ones, larger faces
/// first, then the better size match.
std::vector<RegionHypothesis> hypotheses_from_region(const FaceRegion& region,
                                                     const ModelDatabase& db,
                                                     const RegionHypothesisConfig& config);

}  // namespace depal::algo
