#pragma once
// Final refinement of a verified box's grasp pose against all the range data of its grasp face
// (after verification; the verification outcome never depends on it).
//
// The verified pose comes from one vertex (paper 000, eq. 1) or one face region, refined inside
// the verification from the side points of the face. This step uses every pixel of the face:
//   1. plane: the points inside the face polygon shrunk by a margin, fitted by a trimmed plane
//      fit (normal and height of the grasp face);
//   2. in-plane position and yaw: every face pixel at the face's boundary is an "inside" sample
//      (its ray meets the face, so the face covers where the ray crosses the plane) and, when the
//      next valid pixel outward along the image row or column lies well below the plane, that
//      pixel is an "outside" sample (its ray passed the plane outside the face). Both are taken
//      where their rays cross the fitted plane, which removes the range noise from the in-plane
//      positions (a swept beam's pixel next to a surface above the face along its scan line may
//      be mixed with it: only its footprint's inner end is known to be on the face).
//      The rectangle of the model's face size must contain the inside samples and
//      exclude the outside ones: for each yaw the two offsets lie in intervals (trimmed of a few
//      samples), and the estimate is the centroid of the feasible (yaw, offsets) region. Unlike a
//      least-squares line through the last face pixels it is not pulled by the staircase of a
//      nearly axis-aligned side (the scan lines are 10 mm apart).
// Only sides with outside samples are "seen"; an axis with neither side seen keeps its position.
// The in-plane pose is accepted only when it violates no more samples than the verified pose; a
// shift beyond a bound keeps the verified position (yaw still refined); otherwise the verified
// pose stays, with the reason. Recognition's verdicts are never revisited.
//
// Frames: the cloud and the box are in the detection frame (z up), mm; face coordinates (u, v)
// are along the grasp face's in-plane axes (FaceFrame::u, v), mm from the face centre.

#include <array>
#include <string>
#include <vector>

#include "depal/algorithms/box_evidence.hpp"
#include "depal/algorithms/box_recognition.hpp"
#include "depal/algorithms/sensor_rays.hpp"

namespace depal::algo {

struct BoxRefineConfig {
  /// Plane points: inside the face polygon shrunk by this (mixed pixels and side faces at the
  /// edges stay out), mm.
  double face_margin_mm = 20.0;
  /// A pixel belongs to the face when within this of the face plane (verified plane for the
  /// plane fit, fitted plane for the boundary), mm: ~3 sigma of the LMS's 5 mm range error.
  double face_tolerance_mm = 15.0;
  int min_plane_points = 30;         ///< fewer plane points: no refinement
  double plane_trim_sigmas = 2.5;    ///< plane fit: points beyond this many robust sigmas dropped
  double plane_trim_floor_mm = 3.0;  ///< ... but never within this of the plane
  int plane_passes = 3;              ///< fit, trim, refit
  /// The fitted plane replaces the verified face plane (normal and height). Off: on the sweeps
  /// it measured no better than the verification's own fit of all face points (docs/detect3d.md),
  /// so the samples are taken on the verified plane and only the in-plane pose is refined.
  bool apply_plane = false;
  /// Boundary samples are searched within this of the verified face polygon (pose uncertainty),
  /// mm, and within the image window of the verified evidence grown by window_grow_px.
  double boundary_band_mm = 12.0;
  int window_grow_px = 4;
  /// Farther than flood_free_mm beyond a verified side (its pose uncertainty), a level pixel
  /// joins the face only from a 4-neighbour at least flood_outward_step_mm nearer that side, mm:
  /// a noisy pixel in a narrow gap, level with the face, would otherwise connect the level
  /// neighbour's whole edge beyond the gap (eval3d neat seed 1026: inside samples 10 mm beyond
  /// the side, no rectangle of the model's size fitted).
  double flood_free_mm = 4.0;
  double flood_outward_step_mm = 2.0;
  /// Swept rays: a face pixel beyond the verified face shrunk by this, next to a pixel on the
  /// adjacent scan line that is level with the face but not part of it (a neighbour across a
  /// gap between two scan lines, 4-connected to the face), is not taken as the face, mm.
  double across_line_margin_mm = 5.0;
  /// A pixel outward of a face pixel is off the face when at least this far below the plane, mm
  /// (the side test's step).
  double drop_mm = 20.0;
  /// Pixels walked outward from a face pixel over no-return or ambiguous pixels (removed mixed
  /// pixels, pixels between the face and drop_mm below it) to the first drop.
  int max_walk_px = 3;
  /// The first pixel off the face is mixed (partly on it) when the next pixel outward lies this
  /// much deeper, mm (3 sigma of the LMS range error).
  double mixed_mm = 15.0;
  /// Half the beam divergence of a swept line scanner (deg; 0 = thin rays, e.g. a camera's
  /// pixel centres): a pixel wholly on (off) the face says the face reaches (ends before) its
  /// footprint's outer (inner) end, a mixed pixel that the edge lies within its footprint.
  double footprint_half_deg = 0.0;
  /// A mixed pixel gives an edge point (from the fraction of its footprint on the face, by its
  /// range) when the surface beyond lies at least this far below the face, mm.
  double edge_point_min_drop_mm = 50.0;
  /// ... located within this fraction of the footprint half-width (one of the LMS model's 5
  /// sub-rays covers 0.2 of it; the rest: range noise).
  double edge_point_spread = 0.45;
  /// ... and only on a face within this of level (detection frame z up): the fraction assumes the
  /// surface beyond parallel to the face. A tilted tray (6.6 deg) got its yaw 2.8 deg wrong.
  double edge_point_max_tilt_deg = 2.0;
  /// ... and only where the box's own side face below the edge takes at most this much of the
  /// footprint, mm: a ray running toward the face past a side meets that side face within
  /// (its horizontal travel per depth) x (depth of the surface beyond) of the edge, nearer
  /// than the surface beyond, so the range overstates the fraction on the face (a jumbled
  /// tray's edge points 2-6 mm beyond its side toward the sensor turned its yaw 1.3 deg).
  double edge_point_side_face_mm = 1.0;
  /// Outside samples within this of a face corner (along the side) are not assigned to a side.
  double corner_margin_mm = 10.0;
  int min_side_samples = 5;  ///< a side with fewer outside samples is not seen
  /// Each group of bounds (side x inside/outside) drops this fraction of its most restrictive
  /// samples (noise, mixed pixels at the very edge, stray pixels).
  double trim_fraction = 0.1;
  /// Each bound may be violated by this much (plane and ray-crossing error), mm.
  double tolerance_mm = 1.0;
  /// The refined rectangle is accepted when it violates (beyond tolerance_mm) no more samples
  /// than the verified one, or at most this fraction of all samples (stray samples that the
  /// trimming left out: a tilted tray's verified pose 6.5 mm off along the sweep violated none,
  /// its refined pose, 1.5 mm off, one).
  double max_violation_fraction = 0.02;
  /// The yaw from one least-squares direction through the edge points (each side with at
  /// least edge_yaw_min_points of them its own offset) when its standard error is at most this
  /// and the yaw is feasible, deg; 0 = always the feasible region's centroid.
  double edge_yaw_max_sigma_deg = 0.0;
  int edge_yaw_min_points = 5;
  double max_yaw_deg = 5.0;      ///< yaw search range about the verified yaw (and bound)
  double coarse_step_deg = 0.1;  ///< yaw grid of the feasibility search ...
  double fine_step_deg = 0.005;  ///< ... and of the centroid over the feasible yaws
  /// Each window of yaws (10 coarse steps, one coarse step of fine ones) is evaluated from the
  /// samples that can be a trimmed bound somewhere in it (each bound moves by at most its
  /// sample's distance from the face centre times the yaw change): the same result as every
  /// sample at every yaw (false), from a fraction of the work.
  bool prune_samples = true;
  /// A rectangle shifted farther than this (in the plane) keeps the verified position (the yaw is
  /// still refined), mm: the verified pose is within ~5 mm, and along the sweep the data fixes a
  /// side only to the 10 mm between two scan lines. 0: only the yaw is refined.
  double max_shift_mm = 10.0;
  double max_normal_deg = 3.0;  ///< apply_plane / side_planes: refused when the normal turns more
  /// The grasp face's normal from one fit of the face and the side faces that oblique rays see
  /// (perpendicular to it by the model), each point weighted by its error across its face: the
  /// range error along a ray nearly parallel to a side face moves the point little across it,
  /// so a side fixes the tilt about its own direction (a tray on its side: a 120 mm grasp face
  /// alone is 0.45 deg (1 sigma) noisy across). Applied when a side has enough points with the
  /// lever below, agrees with them and the face agrees with it (below); else the face's normal
  /// (the verified one, or apply_plane's) stays.
  bool side_planes = false;
  double range_sigma_mm = 5.0;      ///< 1-sigma range error along a ray (the sensor's)
  double flatness_sigma_mm = 0.5;   ///< ... plus this across a face (its flatness, the model)
  double side_tolerance_mm = 10.0;  ///< first pass: side points this near the verified side
  double side_trim_sigmas = 3.0;    ///< later passes: points within this many of their sigmas
  int side_passes = 3;              ///< select, fit, reselect about the fit, ...
  /// A side point's ray and the middle side_footprint_fraction of its footprint
  /// (footprint_half_deg) must cross its side face this far inside its edges, mm: a beam
  /// straddling an edge is mixed, but at grazing incidence (rays 3-6 deg off the face) the whole
  /// footprint spans 80-160 mm of a 200 mm side; its outer sub-rays over an edge move the point
  /// by a fraction of a mm across the face.
  double side_margin_mm = 5.0;
  double side_footprint_fraction = 0.5;
  double side_min_incidence_deg = 2.0;  ///< rays nearer parallel to a side do not see it
  /// A side point's neighbours along the scan line (image row) lie at least this far above or
  /// below it along the grasp face's normal, or have no return, mm: a side at grazing incidence
  /// steps 20-100 mm per beam, a level surface next to its plane (a lower neighbour's top) not.
  double side_step_mm = 15.0;
  int side_window_grow_px = 12;    ///< side points: the image window grown this much more
  int min_side_points = 20;        ///< a side face with fewer points is not used
  double min_side_span_mm = 40.0;  ///< ... nor one spanning less along the face normal
  /// Consistency of the fit: each side's points' mean squared residual in their own sigmas, and
  /// the rise of the grasp face's chi-square over its own best tilt (2 degrees of freedom).
  double max_side_chi2 = 4.0;
  double max_face_chi2_rise = 16.0;
  /// The grasp normal's standard error (the largest over the tilt directions, from the
  /// information of the fit that gave it: the face's points alone, or the face and the sides in
  /// view; scaled up by the points' mean chi-square when their noise exceeds range_sigma_mm) above
  /// this refuses the box (BoxRefinement::normal_not_fixed), deg; 0 = never. Needs side_planes.
  /// 0.4 puts the 1 deg pose bar at 2.5 standard errors (1.2 % of a Gaussian beyond it on one
  /// axis): a 250 x 100 mm face alone has 0.45-0.6 deg across its 100 mm (measured normal errors
  /// up to 1.37 deg), a 300 x 120 mm one 0.33-0.41.
  double max_normal_sigma_deg = 0.0;
  /// Throws std::invalid_argument naming the first bad field.
  void validate() const;
};

/// Per-box diagnostics of the refinement.
struct BoxRefinement {
  bool applied = false;   ///< the refined pose replaced the verified one
  bool in_plane = false;  ///< ... including the in-plane position and yaw (else plane only)
  /// Why not applied, or (applied, !in_plane) "plane only: " and why the in-plane pose was kept;
  /// empty when everything was refined.
  std::string reason;
  int plane_points = 0;       ///< points inside the shrunk face polygon used by the final plane fit
  int plane_trimmed = 0;      ///< ... dropped by the trimming
  double plane_rms_mm = 0.0;  ///< rms distance of the used points to the fitted plane
  double plane_rms_before_mm = 0.0;  ///< ... of the same points to the verified face plane
  /// Boundary samples per side (-u, +u, -v, +v of the face, as BoxEvidence::side_support).
  std::array<int, 4> inside_samples{};
  std::array<int, 4> outside_samples{};
  int edge_points = 0;        ///< outside and inside samples at edges located inside a footprint
  int sides_seen = 0;         ///< bit per side with >= min_side_samples outside samples
  bool yaw_measured = false;  ///< the feasible yaws stayed inside the search range
  bool edge_yaw = false;      ///< the yaw came from the edge points' line (edge_yaw_max_sigma_deg)
  /// Feasible yaw range (radians about the face normal, relative to the verified yaw).
  double yaw_min_rad = 0.0, yaw_max_rad = 0.0;
  /// Samples violating their bound by more than tolerance_mm: at the verified in-plane pose
  /// (on the fitted plane) and at the refined one.
  int violations_before = 0, violations_after = 0;
  /// The refined pose relative to the verified one (whether applied or not): in-plane shift of
  /// the grasp face centre (face u, v), its move along the normal, the yaw change about the
  /// normal; normal_change_rad: the fitted plane's normal vs the verified one (applied only with
  /// apply_plane).
  Vec2 shift_uv_mm = Vec2::Zero();
  double height_change_mm = 0.0;
  double shift_mm = 0.0;  ///< |grasp face centre move|
  /// The rectangle's in-plane shift exceeded max_shift_mm: the verified position was kept (the
  /// yaw still refined).
  bool position_kept = false;
  double yaw_change_rad = 0.0;
  double normal_change_rad = 0.0;
  /// side_planes: points of each side face used by the last pass (-u, +u, -v, +v), whether the
  /// joint normal was applied (normal_change_rad is then its turn), and why not.
  std::array<int, 4> side_points{};
  bool side_planes_applied = false;
  std::string side_planes_reason;
  /// side_planes: the standard error of the grasp normal that the box keeps (the joint fit's when
  /// applied, else the face's own), rad (largest over the tilt directions); 0 = not measured.
  double normal_sigma_rad = 0.0;
  /// normal_sigma_rad exceeds max_normal_sigma_deg: the data do not fix the grasp normal to the
  /// pose bar (detect_boxes refuses the box, Rejection::kNormalNotFixed); the pose is unchanged.
  bool normal_not_fixed = false;
};

/// refine_verified_box for every box (its image window from the verification), updating the
/// box pose, grasp position and normal of those refined. `boxes`, `cloud` and `rays` in the
/// detection frame. Returns the diagnostics in box order.
std::vector<BoxRefinement> refine_detected_boxes(
    const OrganizedCloud& cloud, const SensorRays& rays, const BoxRefineConfig& config,
    std::vector<DetectedBox>& boxes, const OrganizedCloud* unfiltered = nullptr,
    const Mat3& R_detect_unfiltered = Mat3::Identity());

/// Refines `box` (detection frame; its grasp face = grasp_face_of(box)) from the valid pixels of
/// `cloud` in the image window rows [row_min, row_max] x columns [col_min, col_max] (the verified
/// evidence region, grown by config.window_grow_px) with the sensor's `rays` (detection frame).
/// `unfiltered`: the same image before the mixed-pixel filter (its frame rotated into the
/// detection frame by R_detect_unfiltered), whose mixed pixels locate the edges within a beam's
/// footprint; nullptr = only `cloud`. Returns the diagnostics; when `applied`, `box` holds the
/// refined pose (same size, same face up), else it is unchanged.
BoxRefinement refine_verified_box(const OrganizedCloud& cloud, const SensorRays& rays, int row_min,
                                  int row_max, int col_min, int col_max,
                                  const BoxRefineConfig& config, OrientedBox& box,
                                  const OrganizedCloud* unfiltered = nullptr,
                                  const Mat3& R_detect_unfiltered = Mat3::Identity());

}  // namespace depal::algo
