#pragma once
// Pose hypotheses (paper 000, section 2.4.1): matching a scene vertex (V_S, V_S^1, V_S^2) to a
// model LFS (V_M, V_M^1, V_M^2) gives the rotation R minimising
//   E^2 = sum_i |R V_M^i - V_S^i|^2          (eq. 1)
// in closed form (SVD of the 3x3 correlation of the direction pairs, with the reflection fix),
// and the translation t = V_S - R V_M (eq. 2).
// Added: hypotheses from a planar face region (face_regions.hpp) whose extent in its plane
// matches a model face; they go through the same verification.

#include <array>
#include <optional>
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

/// A row of k >= 2 faces of one model size side by side along a sweep's motion whose top faces
/// merged into one region: a gap narrower than the line spacing can fall between two scan lines,
/// where no edge separates two faces. The region's extent along the motion must be k times the
/// face's length plus k - 1 gaps of 0 to one line step (within the region tolerances), its width
/// the face's width. Only the two end faces are hypothesised: each is fixed by its outer side and
/// the model size; a middle face's place depends on two unseen gaps.
struct SplitPairHypothesis {
  int model = -1;                  ///< index into ModelDatabase::models
  int faces = 2;                   ///< k: faces in the row
  std::array<OrientedBox, 2> box;  ///< the end faces: low and high end along `along`
  Vec3 along = Vec3::UnitX();      ///< in-plane axis of the region along the motion, box 0 -> 1
  double length_mm = 0.0;          ///< the face's length along `along`
};

/// Split rows of `region` (tried only when its axis u or v lies within max_axis_deg of the
/// motion), k = 2 .. max_faces; the gaps are placed at half a line step.
std::vector<SplitPairHypothesis> split_pair_hypotheses(
    const FaceRegion& region, const ModelDatabase& db, const RegionHypothesisConfig& config,
    const Vec3& motion, double line_step_mm, double max_axis_deg = 10.0, int max_faces = 6);

/// How far each outer side of a split row lies beyond the outermost face row at its end (mm):
/// the scan lines sample the motion every line_step_mm, so each outer side lies a, b = 0 to one
/// step beyond its last row, and the row's k - 1 gaps, hidden between rows, are 0 to one step
/// each: row_span + a + b = k length + gaps. The middle of the interval that leaves for a (and b):
/// its error is at most half that interval, whatever the gaps' distribution. nullopt when no
/// (a, b) fits (the rows span too little or too much for the row of faces).
std::optional<double> split_outer_offset(double row_span_mm, double length_mm, int faces,
                                         double line_step_mm);

/// (length along the motion, box height) of every model face whose other side fits width_mm
/// (within the region tolerances), sorted, each once.
std::vector<Vec2> row_face_kinds(double width_mm, const ModelDatabase& db,
                                 const RegionHypothesisConfig& config);

/// The ways model faces fit a flat region total_mm long along the motion and width_mm wide (its
/// width within the region tolerances): sequences of faces whose other side matches the width,
/// n faces spanning [sum, sum + (n - 1) line_step_mm] (gaps hidden between scan lines), within
/// +-tolerance_mm of total_mm. A sequence whose end faces are both length_mm long (any model)
/// agrees with the split row's end faces; every other one is an alternative, given by its end
/// faces.
struct SplitAlternative {
  int faces = 0;                      ///< faces in the sequence
  std::array<double, 2> length_mm{};  ///< of the faces at the low and the high end
  std::array<double, 2> height_mm{};  ///< their boxes' heights (the model's third size)
};
struct SplitExplanations {
  bool row_fits = false;  ///< `faces` faces of length_mm with gaps of 0 to one line step fit
  bool searched = false;  ///< false: too many faces would fit the extent (not decided)
  std::vector<SplitAlternative> others;
};
SplitExplanations split_explanations(double total_mm, double width_mm, double length_mm, int faces,
                                     const ModelDatabase& db, const RegionHypothesisConfig& config,
                                     double line_step_mm, double tolerance_mm);

}  // namespace depal::algo
