#pragma once
// Hypothesis generation and verification (paper 000, section 2.4, Figs. 5 and 6), strengthened.
//
// For every scene vertex (highest first) and every model LFS (largest face first) a pose
// hypothesis is formed (box_hypothesis.hpp) and verified:
//   paper:  adjacent vertices (closer than the largest model diagonal) are back-transformed into
//           the model frame, V_M^a = R^-1 (V_S^a - t), and compatible when their direction is on
//           the model's feature sphere; two compatible vertices sharing no edge with each other or
//           the generating vertex verify a box, two compatible (or one diagonal) a surface, one
//           sharing an edge needs the plane-fit test; none: rejected;
//   added:  compatible vertices must also lie near the model vertex with matching edge
//           directions, and the range image
//           must agree (box_evidence.hpp): no rays through the box volume, the grasp face seen,
//           planar and bounded by real height steps on all four sides. The pose is then refined
//           from the grasp face's plane and sides and verified again with the refined pose.
// A verified box's compatible vertices leave the list (paper), and so do vertices at its corners.
// Every refusal is counted by reason.

#include <array>
#include <future>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "depal/algorithms/box_evidence.hpp"
#include "depal/algorithms/box_hypothesis.hpp"

namespace depal::algo {

enum class BoxKind { kBox, kSurface };

enum class Rejection {
  kNoCompatibleVertex,  ///< paper: no compatible adjacent vertex
  kNoSeed,              ///< no pixel of the image meets the hypothesised box near the vertex
  kContradiction,       ///< rays pass through the box's volume
  kCoverage,            ///< too little of the grasp face is seen
  kPlaneFit,            ///< grasp face points are not planar / not parallel to the face
  kSideSupport,         ///< a side of the grasp face has no height step outside it
  kRefinement,          ///< the refinement moved the pose too far
  kOverlap,             ///< the box overlaps a box verified before
  kAmbiguousTiling,     ///< the face could be several touching model faces, and the surface
                        ///< around it does not show that it is one box (one box height below)
  kAmbiguousSize,       ///< another model's face of nearly the same size fits the measured
                        ///< extent of the face as well
  kHiddenExtent,        ///< a side is hidden by an occluder, and another model's face fits the
                        ///< extent that the data leave open under it as well
  kAmbiguousDepth,      ///< another model has a face of the same size over a box of another
                        ///< height, and what the face stands on does not tell which
  kAmbiguousSplit,      ///< a flat region split into two faces side by side along the sweep
                        ///< (their gap hidden between scan lines) fits other faces as well
  kSplitEndNotFixed,    ///< a split row's end faces a level face across a gap holding one scan
                        ///< line at most: the end lies next to that line, up to half a line step
                        ///< from where the row places it
  kNormalNotFixed,      ///< after verification: the grasp face and the side faces in view fix
                        ///< the grasp normal only to a standard error above the bar's share
                        ///< (BoxRefineConfig::max_normal_sigma_deg; refused by detect_boxes)
  kCount
};
const char* to_string(Rejection r);

struct RecognitionConfig {
  double sphere_angle_deg = 10.0;       ///< feature-sphere compatibility (paper)
  double vertex_distance_mm = 40.0;     ///< back-transformed vertex to the model vertex (added)
  double vertex_edge_angle_deg = 20.0;  ///< adjacent vertex edges vs the model's edges (added)
  bool paper_vertex_gate = false;       ///< false: also test hypotheses without compatible vertex
  EvidenceConfig evidence;
  double max_contradiction_fraction = 0.02;
  double min_coverage = 0.6;  ///< of the grasp face's grid cells
  double max_plane_rms_mm = 8.0;
  double max_plane_angle_deg = 3.0;        ///< fitted plane vs the refined grasp face normal
  double max_hypothesis_angle_deg = 12.0;  ///< ... vs the unrefined hypothesis (vertex edges)
  double min_side_support = 0.5;           ///< of every side's bins
  int on_top_min_pixels = 8;               ///< occluders over the grasp face that make it "covered"
  int refine_iterations = 3;
  /// Extra side search distance for the unrefined hypothesis (its pose error), mm.
  double hypothesis_slack_mm = 25.0;
  double side_bias_mm = 2.5;  ///< side points lie this far inside the true side (mean)
  double max_refine_shift_mm = 60.0;
  double max_refine_rotation_deg = 10.0;
  double overlap_margin_mm = 10.0;  ///< verified boxes shrunk by this may not overlap
  int max_evidence_tests = 400;     ///< time bound: image tests per cloud
  /// Measure the first image tests of later hypotheses on a second thread while the current one
  /// is decided (evidence_prefetch.hpp; the result is the same).
  bool parallel = true;
  /// Measure every image test in full. false: a measurement stops at the first test that refuses
  /// the box before its side tests (EvidenceLimits), so the trace of a hypothesis refused there
  /// has only the values measured up to it (the rest at their defaults); the decisions are the
  /// same. true for diagnostics that read the trace's evidence (eval3d's miss descriptions).
  bool trace_evidence = false;
  RegionHypothesisConfig regions;  ///< face regions -> hypotheses
  /// A face region is explained by a verified box when its centre lies on the box's grasp face
  /// (within this of its plane): it gives no hypotheses.
  double region_explained_mm = 30.0;
  double region_min_side_support = 0.7;  ///< min_side_support for face-region hypotheses
  double tiling_tolerance_mm = 35.0;     ///< n faces + gaps match a side within this
  // A face that several touching model faces could tile (a carton top = two tray tops) is
  // refused when a seam shows where they would meet (scan lines crossing it dip or break). It is
  // accepted when every seam line is crossed cleanly by scan lines that would have shown a
  // narrow joint (seam_evidence: a beam sees only a few mm into a 1 mm joint unless its ray runs
  // along the joint's walls), and no neighbour stands level with the face (a joint too narrow to
  // show would hide the neighbours' joints too), or when a side wall of the box is seen below
  // the tiling boxes' height and ending above where any box flush under them would end (wall_*
  // below). Otherwise a surface one tiling-box height below
  // some side refuses it, and the surface one box height below some side (what it stands on)
  // accepts it. Otherwise the data cannot tell: refused.
  double support_tolerance_mm = 15.0;  ///< |depth outside - box height| for "stands on it"
  /// Two box heights nearer than 2 support_tolerance_mm (a carton's 180 vs a tray's 200 on its
  /// side) are told apart by the surfaces within half their difference of each, when that is at
  /// least this (2 sigma of a 5 mm range error: a surface at one height puts ~2 % of its pixels
  /// within it of the other, 20 mm off).
  double support_resolution_mm = 10.0;
  /// A surface below a side (what a box stands on) is made of pixels level with both their row
  /// neighbours within this (side_profiles' level_step_mm; ~2 sigma of the difference of two
  /// 5 mm range errors): not a gap's mixed pixels or a wall seen by oblique beams. 0: every
  /// pixel counts.
  double support_level_mm = 15.0;
  double support_band_inner_mm = 8.0;  ///< band outside the sides searched for the support, mm
  double support_band_outer_mm = 80.0;
  int support_window_px = 14;          ///< image search window around the box region
  int min_support_pixels = 4;          ///< pixels at the hypothesis' height on one side ...
  double min_support_fraction = 0.3;   ///< ... and this fraction of the side's lower pixels
  int alternative_support_pixels = 3;  ///< pixels at the tiling boxes' height on any side ...
  double alternative_support_fraction = 0.1;  ///< ... and this fraction refute the hypothesis
  /// false: such a face is verified with DetectedBox::may_be_touching_boxes set instead of
  /// refused, for a caller that can rule the touching boxes out by other means (the cell's
  /// vacuum probe across the joints they would have).
  bool refuse_ambiguous_tiling = true;
  double lower_pixel_depth_mm = 20.0;  ///< outside pixels at least this far below are "lower"
  /// Level neighbours: >= alternative_support_pixels pixels within support_tolerance_mm of the
  /// face plane between support_band_inner_mm and this far outside a side.
  double level_band_outer_mm = 40.0;
  SeamConfig seam;                 ///< what counts as a clean crossing of a seam line
  int seam_min_gaps = 3;           ///< a seam shows when this many scan lines ...
  double seam_gap_fraction = 0.2;  ///< ... and this fraction of its crossings dip or break
  /// A seam line is clean (no joint there) when at least this many scan lines cross it where a
  /// joint of seam.min_joint_mm would have shown (SeamEvidence::decisive) and at most
  /// seam_max_clean_gaps of all its crossings dip or break (noise); 0 = a clean seam never
  /// decides (sensors whose neighbouring pixels' footprints do not touch, e.g. cameras).
  int seam_min_decisive = 2;
  int seam_max_clean_gaps = 2;
  /// Two boxes tiling the face across one axis whose sides' points (at least this many on each
  /// of the two sides) lie farther apart than the boxes' two lengths need a gap between them
  /// (required_seam in the source): its seam line is placed mid-way and a clean crossing is
  /// decisive where a joint of that width would have shown, whatever stands level beside.
  int seam_side_points = 5;
  /// A box side wall seen (wall_extent) on wall_min_bins bins of one side continuing at least
  /// wall_margin_mm below the tiling boxes' height and ending (a look past the wall) before that
  /// height plus the smallest model size refutes the tiling boxes: under them a flush box shorter
  /// than any model would continue their walls. Weighed after the seams, before the surfaces
  /// around the face. 0 = walls never decide. Two bins: a wall tilted a few degrees toward the
  /// sensor projects onto 2-3 scan lines, so its bins hold samples of the same few lines; two
  /// tilted trays tiling a carton top never showed such a bin, on a flush tray at most one
  /// (docs/detect3d.md, "Walls on two bins").
  WallConfig wall;
  double wall_margin_mm = 15.0;
  int wall_min_bins = 2;
  /// A face whose size is near another model face's (within tiling_tolerance_mm) is accepted
  /// only when, along some axis where they differ, the other size lies outside the extent that
  /// the face's edges leave open: each edge lies between its last sample on the face and its
  /// first one off it (face_edges; samples lie a line step or a beam spacing apart), widened by
  /// these. Outward: an off-face sample's beam centre lies up to half its footprint inside the
  /// edge (LMS 0.25 deg at 1.4 m: 3 mm), and the pose.
  double size_margin_mm = 4.0;
  /// A real box may be up to this much longer or shorter than its model along each side
  /// (manufacturing, bulging). The size tests give the other models' boxes this slack: another
  /// model face is told apart only when it lies this far (n boxes: n times) outside the measured
  /// extent, and two boxes that the face's sides hold apart need a gap this much narrower per box.
  double model_size_tolerance_mm = 2.0;
  /// Inward: a face-plane sample's footprint lies mostly on the face (within side_step_mm of
  /// it: 3 of 5 sub-rays off over a drop under 33 mm), its centre at most a quarter footprint
  /// beyond the edge; plus, where the wall under the side faces the sensor, how far beyond the
  /// side its samples less than side_step_mm down cross the face plane (from the rays).
  double edge_inner_margin_mm = 1.5;
  double edge_bin_mm = 3.0;  ///< bins of the profiles across the sides that locate the face's edges
  /// A located edge farther than this inside its side contradicts the side test: the extent is
  /// not measured (the face is refused when another model's face is that near in size).
  double max_edge_inside_mm = 20.0;
  /// A side of the grasp face that no drop backs but that an occluder hides (hidden_side: the
  /// face seen up to where something nearer the sensor hides it) does not refuse the box when
  /// the opposite side is backed; the box is then placed across it from the opposite side's edge
  /// and the model size. The box is refused (kHiddenExtent) when another model face fits too:
  /// across an axis with a hidden side an extent between the face's farthest sample and the
  /// nearest look past the plane beyond the side (each widened by hidden_extent_slack_mm), across
  /// the other axis the face's extent (within tiling_tolerance_mm, unless the measured extent is
  /// size_margin_mm nearer the face's own).
  bool hidden_sides = true;
  HiddenSideConfig hidden;
  double hidden_extent_slack_mm = 10.0;
  /// ... and when the face is seen over at least this fraction of its extent across the hidden
  /// side (the in-plane rotation comes from the other sides; seen over ~70 % beside a taller
  /// neighbour that also hides parts of them, a neat layer's tray turned up to 1.9 deg wrong).
  double hidden_min_seen = 0.8;
  /// Such a box is placed across the hidden side from the opposite side's edge (side_offset of
  /// the crossings within this of it, at least this many face samples and looks past the plane).
  double hidden_edge_range_mm = 25.0;
  int hidden_edge_samples = 5;
  // Split pairs (swept rays only): a face region that no face hypothesis explains, twice a model
  // face long along the motion plus a gap of up to one scan-line step (split_pair_hypotheses),
  // gives the two faces, each verified with its side toward the other unbacked (the gap fell
  // between two scan lines: the faces continue level into each other). Both must verify and lie
  // at one height, each must be seen standing on a surface one own box height below some side
  // of its face (what the row stands on lies under both ends: a surface beside one end only may
  // be a neighbour's top), and every other sequence of model faces fitting their outer sides'
  // distance (split_explanations) must be refuted at an end where its face differs: the
  // surroundings of that end's face show no surface at the other box's height (heights nearer
  // than 2 support tolerances within half their difference: support_resolution_mm); else both
  // are refused (kAmbiguousSplit). One end verified while the other is refused by its side tests
  // only (its face seen) is decided alone: its own box height below two of its sides, and every
  // other model face of its width refuted by the heights there (a face of another length at its
  // own height never is); it is placed from its own outer side.
  bool split_pairs = true;
  double split_tolerance_mm = 15.0;   ///< outer sides' distance vs the faces (+ gap), mm
  double split_axis_deg = 10.0;       ///< region axis vs the motion
  double split_max_height_mm = 10.0;  ///< the two grasp faces' heights differ by at most this
  /// Both ends of a split row are placed mid-way in the line step their outer sides can lie in:
  /// up to half a step (5 mm) off when the side lies next to a scan line. Beyond a narrow gap
  /// (one scan line at most, then a level face: >= split_narrow_fraction of the profile pixels
  /// within two line steps of the side, and >= split_narrow_min_pixels, within
  /// support_tolerance_mm of the face's height) it does (tightly packed layers: the gap of a few
  /// mm holds the line), so the pair is refused (kSplitEndNotFixed).
  double split_narrow_fraction = 0.3;
  int split_narrow_min_pixels = 5;
};

/// A verified box, in the frame of the cloud given to recognise_boxes (z up), mm.
struct DetectedBox {
  int model = 0;
  BoxKind kind = BoxKind::kSurface;
  OrientedBox box;                     ///< pose of the model frame (centre, model axes) and size
  int grasp_face = 0;                  ///< 0..5 = -x, +x, -y, +y, -z, +z of the model frame
  Vec3 grasp_position = Vec3::Zero();  ///< centre of the grasp face
  Vec3 grasp_normal = Vec3::UnitZ();   ///< outward unit normal of the grasp face
  bool free = false;                   ///< nothing detected on top of the grasp face
  bool graspable = false;              ///< the chosen pick (grasp.hpp)
  std::string reason;                  ///< why (not) graspable
  int vertex = -1;                     ///< generating scene vertex, -1 = from a face region
  int lfs = -1;                        ///< matched LFS, -1 = from a face region
  int compatible_vertices = 0;
  int on_top = 0;  ///< occluder pixels over the grasp face
  double coverage = 0.0;
  double contradiction_fraction = 0.0;
  double plane_rms_mm = 0.0;
  double min_side_support = 0.0;
  /// Verified with the tiling refusal deferred (RecognitionConfig::refuse_ambiguous_tiling =
  /// false): touching boxes of the models could make this face, and the image does not show that
  /// it is one box. Never set with the default config.
  bool may_be_touching_boxes = false;
  /// Sides of the grasp face (bit s for side s = -a, +a, -b, +b, as BoxEvidence::side_support)
  /// that an occluder hides (RecognitionConfig::hidden_sides): placed from the opposite side by
  /// the model size; 0 = every side backed by a drop.
  int hidden_sides = 0;
  /// Image window (rows, columns) of the verified evidence region, for the final refinement.
  int row_min = 0, row_max = -1, col_min = 0, col_max = -1;
  /// Index into RecognitionResult::trace of the hypothesis it was verified from (-1: none).
  int trace_record = -1;
};

/// One hypothesis that reached the image tests, and how far it got (diagnostics: which test
/// refused a box, on what evidence).
struct HypothesisRecord {
  int vertex = -1;  ///< generating scene vertex, -1 = from a face region
  int lfs = -1;     ///< index into ModelDatabase::lfs, -1 = from a face region
  int model = -1;
  OrientedBox hypothesis;  ///< the unrefined pose (eq. 1 and 2), frame of the cloud given
  OrientedBox box;         ///< the last pose tested (refined when stage > 0), same frame
  int stage = 0;  ///< 0 = tests of the unrefined pose, k = after the k-th refinement; the final
                  ///< tests (refinement shift, tiling, overlap) run at stage refine_iterations
  std::optional<Rejection> rejection;  ///< nullopt: verified (became a DetectedBox)
  // The last evidence measured (with RecognitionConfig::trace_evidence false, only up to the
  // test that refused it).
  double coverage = 0.0;
  double contradiction_fraction = 0.0;
  double plane_rms_mm = 0.0;
  std::array<double, 4> side_support{};
};

struct RecognitionResult {
  std::vector<DetectedBox> boxes;
  std::vector<HypothesisRecord> trace;  ///< every hypothesis that reached the image tests
  int hypotheses = 0;                   ///< vertex x LFS matches formed
  int region_hypotheses = 0;            ///< face-region hypotheses tried
  int evidence_tests = 0;               ///< hypotheses that reached the image tests
  std::array<int, static_cast<size_t>(Rejection::kCount)> rejections{};
  int refused = 0;  ///< hypotheses refused by the image tests (after the paper's gate)
  bool budget_exhausted = false;
  int tests_measured_ahead = 0;  ///< first image tests measured on the second thread
  /// With face regions found concurrently: how long the vertex pass's end waited for them, us.
  double regions_wait_us = 0.0;
  double time_us = 0.0;  ///< wall time, waiting for concurrent face regions included
};

/// The pose refinement step: plane normal and height of the grasp face from its plane fit,
/// in-plane rotation from the lines of the side points, in-plane position from opposite sides
/// (or one side and the model size; side points lie side_bias_mm inside the true side on average).
OrientedBox refine_box_pose(const OrientedBox& box, const BoxEvidence& evidence,
                            double side_bias_mm);

/// `cloud`, `rays` and `regions` in the detection frame (z up). After the vertices, the face
/// regions that no verified box explains give hypotheses (hypotheses_from_region), verified the
/// same way.
RecognitionResult recognise_boxes(const OrganizedCloud& cloud,
                                  std::span<const SceneVertex> vertices, const ModelDatabase& db,
                                  const SensorRays& rays, const RecognitionConfig& config,
                                  std::span<const FaceRegion> regions = {});
/// The same result, with the face regions still being found on another thread (detect_boxes):
/// the vertex hypotheses are tested meanwhile; the regions' image tests are predicted for the
/// prefetch (evidence_prefetch.hpp) as soon as `regions` is ready, and it is waited for before
/// the first region hypothesis.
RecognitionResult recognise_boxes(const OrganizedCloud& cloud,
                                  std::span<const SceneVertex> vertices, const ModelDatabase& db,
                                  const SensorRays& rays, const RecognitionConfig& config,
                                  const std::shared_future<FaceRegionResult>& regions);

}  // namespace depal::algo
