#pragma once
// Pose hypotheses (paper 000, section 2.4.1): matching a scene vertex (V_S, V_S^1, V_S^2) to a
// model LFS (V_M, V_M^1, V_M^2) gives the rotation R minimising
//   E^2 = sum_i |R V_M^i - V_S^i|^2          (eq. 1)
// in closed form (SVD of the 3x3 correlation of the direction pairs, with the reflection fix),
// and the translation t = V_S - R V_M (eq. 2).

#include <span>

#include "depal/algorithms/model_db.hpp"
#include "depal/algorithms/vertices.hpp"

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

}  // namespace depal::algo
