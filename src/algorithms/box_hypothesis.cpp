#include "depal/algorithms/box_hypothesis.hpp"

#include <Eigen/SVD>
#include <algorithm>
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

std::vector<RegionHypothesis> hypotheses_from_region(const FaceRegion& region,
                                                     const ModelDatabase& db,
                                                     const RegionHypothesisConfig& config) {
  std::vector<RegionHypothesis> out;
  const Vec3 n = region.plane.normal;
  for (size_t m = 0; m < db.models.size(); ++m) {
    const Vec3& size = db.models[m].model.size_mm;
    for (int axis = 0; axis < 3; ++axis) {
      // The face's in-plane model axes, both ways round onto the region's (u, v).
      const int a0 = (axis + 1) % 3, b0 = (axis + 2) % 3;
      for (const auto& [a, b] : {std::pair{a0, b0}, std::pair{b0, a0}}) {
        const Vec2 face(size[a], size[b]);
        // Offsets of the face centre from the region centre along u, v (two when partial).
        std::array<std::vector<double>, 2> shifts;
        double error = 0.0;
        bool fits = true;
        for (int k = 0; k < 2; ++k) {
          const double extent = region.size_mm[k], want = face[k];
          error += std::abs(want - extent);
          if (extent > want + config.max_long_mm || extent < config.min_partial_fraction * want)
            fits = false;
          else if (extent >= want - config.max_short_mm)
            shifts[static_cast<size_t>(k)] = {0.0};
          else
            shifts[static_cast<size_t>(k)] = {0.5 * (want - extent), -0.5 * (want - extent)};
        }
        if (!fits) continue;
        Mat3 R;
        R.col(a) = region.u;
        R.col(b) = region.v;
        R.col(axis) = n;
        if (R.determinant() < 0.0) R.col(b) = -region.v;
        for (double su : shifts[0])
          for (double sv : shifts[1]) {
            RegionHypothesis h;
            h.model = static_cast<int>(m);
            h.box.size_mm = size;
            h.box.T_world_box.linear() = R;
            h.box.T_world_box.translation() =
                region.centre + su * region.u + sv * region.v - 0.5 * size[axis] * n;
            h.size_error_mm = error;
            h.face_area_mm2 = face.x() * face.y();
            h.partial = shifts[0].size() > 1 || shifts[1].size() > 1;
            out.push_back(h);
          }
      }
    }
  }
  // Whole faces before partly hidden ones; larger faces first (as the LFS list, paper 000 2.4.2:
  // a smaller face fits inside a larger one, not the other way round); then the better match.
  std::stable_sort(out.begin(), out.end(),
                   [](const RegionHypothesis& x, const RegionHypothesis& y) {
                     if (x.partial != y.partial) return y.partial;
                     const double ax = x.face_area_mm2, ay = y.face_area_mm2;
                     return ax != ay ? ax > ay : x.size_error_mm < y.size_error_mm;
                   });
  return out;
}

}  // namespace depal::algo
