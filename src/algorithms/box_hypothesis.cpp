#include "depal/algorithms/box_hypothesis.hpp"

#include <Eigen/SVD>
#include <cmath>

namespace depal::algo {

std::optional<Mat3> rotation_from_directions(std::span<const Vec3> from, std::span<const Vec3> to) {
  if (from.size() != to.size() || from.size() < 2) return std::nullopt;
  Mat3 H = Mat3::Zero();
  for (size_t i = 0; i < from.size(); ++i) H.noalias() += from[i] * to[i].transpose();
  Eigen::JacobiSVD<Mat3> svd(H, Eigen::ComputeFullU | Eigen::ComputeFullV);
  // Rank < 2 (parallel directions): the rotation about them is undetermined.
  if (svd.singularValues()(1) < 1e-9) return std::nullopt;
  const Mat3 U = svd.matrixU(), V = svd.matrixV();
  Mat3 D = Mat3::Identity();
  D(2, 2) = (V * U.transpose()).determinant() < 0.0 ? -1.0 : 1.0;
  return Mat3(V * D * U.transpose());
}

std::optional<PoseHypothesis> make_hypothesis(const SceneVertex& vertex, const ModelDatabase& db,
                                              int lfs_index) {
  const LocalFeatureSet& l = db.lfs[static_cast<size_t>(lfs_index)];
  const Vec3 from[2] = {l.dir1, l.dir2};
  const Vec3 to[2] = {vertex.dir1, vertex.dir2};
  const auto R = rotation_from_directions(from, to);
  if (!R) return std::nullopt;
  PoseHypothesis h;
  h.lfs = lfs_index;
  h.model = l.model;
  h.T_scene_model.linear() = *R;
  h.T_scene_model.translation() = vertex.position - *R * l.vertex_mm;
  h.match_error = std::sqrt((*R * l.dir1 - vertex.dir1).squaredNorm() +
                            (*R * l.dir2 - vertex.dir2).squaredNorm());
  return h;
}

}  // namespace depal::algo
