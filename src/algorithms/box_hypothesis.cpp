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

namespace {

// The box of `size` whose face normal to model axis `axis` lies on the region's plane (normal
// up) centred at face_centre, model axis a along `along` (u or v of the region), b across.
OrientedBox box_on_region(const FaceRegion& region, const Vec3& size, int axis, int a, int b,
                          const Vec3& along, const Vec3& face_centre) {
  const Vec3& n = region.plane.normal;
  Mat3 R;
  R.col(a) = along;
  R.col(b) = n.cross(along);
  R.col(axis) = n;
  if (R.determinant() < 0.0) R.col(b) = -R.col(b);
  OrientedBox box;
  box.size_mm = size;
  box.T_world_box.linear() = R;
  box.T_world_box.translation() = face_centre - 0.5 * size[axis] * n;
  return box;
}

// Whether a region `width` wide (its measured extent) can be a face `face_width` wide.
bool width_fits(double width, double face_width, const RegionHypothesisConfig& config) {
  return width <= face_width + config.max_long_mm && width >= face_width - config.max_short_mm;
}

}  // namespace

std::vector<RegionHypothesis> hypotheses_from_region(const FaceRegion& region,
                                                     const ModelDatabase& db,
                                                     const RegionHypothesisConfig& config) {
  std::vector<RegionHypothesis> out;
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
        for (double su : shifts[0])
          for (double sv : shifts[1]) {
            RegionHypothesis h;
            h.model = static_cast<int>(m);
            h.box = box_on_region(region, size, axis, a, b, region.u,
                                  region.centre + su * region.u + sv * region.v);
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

std::vector<SplitPairHypothesis> split_pair_hypotheses(const FaceRegion& region,
                                                       const ModelDatabase& db,
                                                       const RegionHypothesisConfig& config,
                                                       const Vec3& motion, double line_step_mm,
                                                       double max_axis_deg, int max_faces) {
  std::vector<SplitPairHypothesis> out;
  for (int k = 0; k < 2; ++k) {
    Vec3 along = k == 0 ? region.u : region.v;
    const double c = along.dot(motion);
    if (std::abs(c) < std::cos(deg2rad(max_axis_deg))) continue;
    if (c < 0.0) along = -along;
    const double extent = region.size_mm[k], width = region.size_mm[1 - k];
    for (size_t m = 0; m < db.models.size(); ++m) {
      const Vec3& size = db.models[m].model.size_mm;
      for (int axis = 0; axis < 3; ++axis)
        for (int a = 0; a < 3; ++a) {
          if (a == axis) continue;
          const int b = 3 - axis - a;
          const double length = size[a];
          if (!width_fits(width, size[b], config)) continue;
          for (int n = 2; n <= max_faces; ++n) {
            // The row spans n L + [0, (n - 1) step]; the region's extent falls short of it by
            // up to max_short_mm or exceeds it by up to max_long_mm, as for one face.
            if (extent + config.max_short_mm < n * length ||
                extent - config.max_long_mm > n * length + (n - 1) * line_step_mm)
              continue;
            SplitPairHypothesis h;
            h.model = static_cast<int>(m);
            h.faces = n;
            h.along = along;
            h.length_mm = length;
            const double offset = 0.5 * (n - 1) * (length + 0.5 * line_step_mm);
            for (int i = 0; i < 2; ++i)
              h.box[static_cast<size_t>(i)] =
                  box_on_region(region, size, axis, a, b, along,
                                region.centre + (i == 0 ? -offset : offset) * along);
            out.push_back(h);
          }
        }
    }
  }
  return out;
}

std::optional<double> split_outer_offset(double row_span_mm, double length_mm, int faces,
                                         double line_step_mm) {
  const double step = line_step_mm;
  if (!(step > 0.0) || faces < 2) return std::nullopt;
  // a + b = k L - row_span + gaps, gaps in [0, (k - 1) step): one offset, given the other in
  // [0, step), lies in [lo, hi); the middle of that interval bounds its error by half of it,
  // whatever the distribution of the gaps (neat layers: 5-30 mm, tight: 1-3 mm).
  const double sum_lo = faces * length_mm - row_span_mm;
  const double sum_hi = sum_lo + (faces - 1) * step;
  const double lo = std::max(0.0, sum_lo - step), hi = std::min(step, sum_hi);
  if (hi <= lo) return std::nullopt;
  return 0.5 * (lo + hi);
}

std::vector<Vec2> row_face_kinds(double width_mm, const ModelDatabase& db,
                                 const RegionHypothesisConfig& config) {
  std::vector<Vec2> kinds;
  for (const ModelEntry& m : db.models)
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b)
        if (a != b && width_fits(width_mm, m.model.size_mm[b], config))
          kinds.emplace_back(m.model.size_mm[a], m.model.size_mm[3 - a - b]);
  std::sort(kinds.begin(), kinds.end(), [](const Vec2& x, const Vec2& y) {
    return x.x() != y.x() ? x.x() < y.x() : x.y() < y.y();
  });
  kinds.erase(std::unique(kinds.begin(), kinds.end()), kinds.end());
  return kinds;
}

SplitExplanations split_explanations(double total_mm, double width_mm, double length_mm, int faces,
                                     const ModelDatabase& db, const RegionHypothesisConfig& config,
                                     double line_step_mm, double tolerance_mm) {
  SplitExplanations out;
  const double gaps = total_mm - faces * length_mm;
  out.row_fits = gaps >= -tolerance_mm && gaps <= (faces - 1) * line_step_mm + tolerance_mm;
  const std::vector<Vec2> kinds = row_face_kinds(width_mm, db, config);
  // Bound the search (sequences of up to 12 faces); beyond it the split is not decided.
  if (kinds.empty() || total_mm > 12.0 * kinds.front().x()) return out;
  out.searched = true;
  std::vector<Vec2> seq;
  auto extend = [&](auto&& self, double sum) -> void {
    if (sum > total_mm + tolerance_mm) return;
    const int n = static_cast<int>(seq.size());
    if (n > 0 && sum + (n - 1) * line_step_mm >= total_mm - tolerance_mm) {
      const bool agrees = n >= 2 && std::abs(seq.front().x() - length_mm) <= tolerance_mm &&
                          std::abs(seq.back().x() - length_mm) <= tolerance_mm;
      const SplitAlternative alt{
          n, {seq.front().x(), seq.back().x()}, {seq.front().y(), seq.back().y()}};
      const bool known = std::any_of(out.others.begin(), out.others.end(), [&](const auto& o) {
        return o.length_mm == alt.length_mm && o.height_mm == alt.height_mm;
      });
      if (!agrees && !known) out.others.push_back(alt);
    }
    for (const Vec2& f : kinds) {
      seq.push_back(f);
      self(self, sum + f.x());
      seq.pop_back();
    }
  };
  extend(extend, 0.0);
  return out;
}

}  // namespace depal::algo
