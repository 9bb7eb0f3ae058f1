#pragma once
// What the range image says about a hypothesised box: the strengthened part of the verification
// (beyond paper 000). The pixels whose rays meet the box (grown by a margin) are found by a flood
// fill from a seed pixel and classified along their rays:
//   * support: the point lies on the box's visible surface (within the tolerance);
//   * contradiction: the ray passed through the box's (shrunk) volume - the box cannot be there;
//   * occluder: the point lies in front of the box; over the grasp face it means "on top".
// On the grasp face (the face whose outward normal is nearest up) it also measures the coverage,
// a plane fit (the paper's plane-fit test) and, for each of its four sides, how much of the side
// is backed by a height discontinuity just outside it (edges must be real, so touching boxes of
// the same height are refused instead of guessed).

#include <array>
#include <cmath>
#include <cstdint>
#include <optional>
#include <span>
#include <vector>

#include "depal/algorithms/sensor_rays.hpp"
#include "depal/geometry/box.hpp"
#include "depal/geometry/fit.hpp"
#include "depal/geometry/scan.hpp"

namespace depal::algo {

struct EvidenceConfig {
  double surface_tolerance_mm = 15.0;  ///< |distance along the ray| to the surface for support
  double margin_mm = 15.0;             ///< region = box grown by this; contradictions: shrunk by it
  double coverage_cell_mm = 15.0;      ///< grid cell for the grasp face coverage
  double side_band_mm = 15.0;          ///< a side point lies within this (inward) of the side
  double side_outward_mm = 6.0;        ///< ... or this far outside it (pose uncertainty)
  double side_step_mm = 20.0;          ///< height step just outside the face that marks a real side
  double riser_beyond_mm = 15.0;       ///< a step up must lie at most this far beyond the side
  /// Whether a step up (a taller neighbour) backs a side at all. Off by default: the face may
  /// continue under the neighbour, so only a drop (a visible gap or the box's own side) counts.
  bool risers_count = false;
  int side_search_px = 3;  ///< pixels searched outward for the first valid one
  /// Up to this many pixels passed outward extend the search by one pixel each: no-return
  /// pixels and pixels below the face that lie at the side (within side_outward_mm). A camera
  /// sees a box's own side faces obliquely or, at grazing incidence, not at all: up to ~35 px of
  /// them (a 180 mm side 700 mm off the optical axis at 1.3 m) lie between a face and the
  /// surface below it. 0 = the first side_search_px pixels only (a line scanner).
  int side_descent_px = 0;
  /// > 0: the sensor returns nothing from a surface its ray meets beyond this incidence (deg
  /// from the surface normal; a depth camera, sim::CameraConfig::max_incidence_deg). Then a
  /// band of no-return pixels beyond a side, followed by a surface level with the face or lower,
  /// backs the side when a gap there explains the band: the rays over it meet the gap's walls
  /// (planes along the side, normal to the face) beyond that incidence, and the band is no
  /// wider than such a ray gets across within the box's own height (wider, it would have seen
  /// the bottom). Two boxes of one height with a gap of a few pixels between them show exactly
  /// that to a camera looking down. 0 = off (a line scanner: no-return pixels back nothing).
  double no_return_incidence_deg = 0.0;
  double side_bin_mm = 20.0;       ///< bin length for the side support fraction
  int max_region_pixels = 400000;  ///< flood fill bound
  int seed_window_px = 6;          ///< seeds searched within this of the seed pixel
  /// false = the fast paths, with the same result: central rays (a camera) classify each pixel's
  /// ray without divisions where it is clearly inside or outside each box face and depth band
  /// (the slab tests decide the rest); swept and parallel rays, given the ray lengths, run the
  /// slab tests on four pixels at once (AVX, where the CPU has it). true = the slab tests one
  /// pixel at a time (to test the fast paths against).
  bool exact_classification = false;
};

/// Reusable buffers (sized to the image on first use); not shared between threads.
struct EvidenceWorkspace {
  /// Per pixel: the id of the last measurement that visited it (above the low 3 bits) and what
  /// it found there (bits 1 = in the region, 2 = grasp-face support, 4 = reached by the flood
  /// fill).
  std::vector<uint32_t> state;
  /// Swept and parallel rays: per pixel, the id of the last measurement that classified it
  /// (above the low 3 bits) and what its ray met (below), classified four at a time ahead of
  /// the flood fill's visit.
  std::vector<uint32_t> codes;
  std::vector<int> queue;  ///< flood fill seeds
  std::vector<int> face_pixels;
  std::vector<Vec3> points;
  std::vector<char> cells;
  uint32_t id = 0;
};

struct BoxEvidence {
  bool seeded = false;              ///< a seed pixel was found near the seed position
  int region_pixels = 0;            ///< pixels whose rays meet the grown box
  int support = 0;                  ///< points on the box's visible surface
  int contradictions = 0;           ///< rays through the shrunk box volume
  int on_top = 0;                   ///< occluders in front of the grasp face
  int grasp_face = 0;               ///< 0..5 = -x, +x, -y, +y, -z, +z of the box frame
  int face_points = 0;              ///< support points on the grasp face
  double coverage = 0.0;            ///< fraction of grasp-face grid cells with a support point
  std::optional<Plane> face_plane;  ///< least-squares plane of the grasp-face support points
  std::array<double, 4>
      side_support{};  ///< per side (-a, +a, -b, +b of the face): fraction of bins
  /// Image bounding box of the region's pixels (rows, columns; empty when region_pixels = 0).
  int row_min = 0, row_max = -1, col_min = 0, col_max = -1;
  /// Side points in face coordinates (u along the face's first axis, v along the second, mm from
  /// the face centre), for the pose refinement.
  std::array<std::vector<Vec2>, 4> side_points;
  /// false: measure_box stopped at a failed EvidenceLimits test (the measurements after it are
  /// left at their defaults).
  bool complete = true;
  /// Pixels classified by the slab tests (every one for parallel and swept rays; for central
  /// rays only those the division-free test left undecided, EvidenceConfig::exact_classification).
  int slab_pixels = 0;
  double contradiction_fraction() const {
    return support + contradictions > 0 ? double(contradictions) / (support + contradictions) : 1.0;
  }
  double min_side_support() const;
};

/// The verification's refusal thresholds on the grasp face, in the order it applies them after
/// the seed (box_recognition.hpp): through the box, coverage, plane fit. Given to measure_box, the
/// measurement stops at the first one the box fails (`complete` false): the later measurements
/// (coverage, plane, side tests) cannot change that refusal, so they are not made.
struct EvidenceLimits {
  double max_contradiction_fraction = 1.0;
  double min_coverage = 0.0;
  double max_plane_rms_mm = 1e300;
  double min_plane_cos = -1.0;  ///< |fitted plane normal . grasp face normal| below this fails
  bool contradicted(const BoxEvidence& ev) const {
    return ev.contradiction_fraction() > max_contradiction_fraction;
  }
  bool uncovered(const BoxEvidence& ev) const { return ev.coverage < min_coverage; }
  bool not_planar(const BoxEvidence& ev, const Vec3& face_normal) const {
    return !ev.face_plane || ev.face_plane->rms > max_plane_rms_mm ||
           std::abs(ev.face_plane->normal.dot(face_normal)) < min_plane_cos;
  }
};

/// Index (0..5) of the box face whose outward normal is nearest +z (up).
int grasp_face_of(const OrientedBox& box);
/// The face's two in-plane box axes (a < b) and its outward normal.
struct FaceFrame {
  int axis;     ///< normal axis
  double sign;  ///< +1 or -1
  int a, b;     ///< in-plane axes
  Vec3 centre, normal, u, v;
  Vec2 half;  ///< half sizes along u, v
};
FaceFrame face_frame(const OrientedBox& box, int face);

/// Profiles across the sides of a face (sides -a, +a, -b, +b as BoxEvidence::side_support): for
/// every valid pixel whose position projects onto a side's extent, between inside_mm inside and
/// outside_mm outside that side, (offset, depth): offset > 0 outside the side, depth > 0 below the
/// face plane (mm). Searched within the image window of `evidence`'s region grown by window_px.
/// What the box stands on, and where its face really ends, show here. With `rays`, a pixel's
/// offset is where its ray crosses the face plane (where the face would have been seen) instead
/// of where the point lies: a lower surface seen past a side lies anywhere beyond it along an
/// oblique ray (a scanner's fan, a camera), and "inside" it along a tilted face's axis.
/// level_step_mm > 0: only pixels on a surface parallel to the face along their image row (both
/// row neighbours valid, their depths within level_step_mm of the pixel's): a narrow gap's mixed
/// pixels and a wall seen by oblique beams (depths stepping by tens of mm per beam) lie at any
/// height and are no surface something could stand on. `points`: each profile entry's pixel
/// (cloud frame), in the same order.
std::array<std::vector<Vec2>, 4> side_profiles(const OrganizedCloud& cloud, const FaceFrame& face,
                                               const BoxEvidence& evidence, double inside_mm,
                                               double outside_mm, int window_px,
                                               const SensorRays* rays = nullptr,
                                               double level_step_mm = 0.0,
                                               std::array<std::vector<Vec3>, 4>* points = nullptr);

/// Where a face ends across one side (offsets, mm, > 0 outside the side): between the last
/// sample on the face plane and the first one off it. The samples lie a beam or scan-line
/// spacing apart (a side parallel to the sweep's lines is sampled every line step, 10 mm), so
/// the edge is known only within that interval.
struct FaceEdge {
  double inner;  ///< offset of the farthest face-plane sample before `outer` (= outer if none)
  double outer;  ///< offset of the first sample off the face plane (the edge bin's nearest)
};

/// Where the face really ends across each side: scanning a side's profile outward in bins of
/// bin_mm, the first bin whose pixels are mostly more than height_tolerance_mm off the face
/// plane holds `outer` (its nearest such pixel); `inner` is the farthest pixel within the
/// tolerance nearer than that. nullopt when no bin qualifies.
std::array<std::optional<FaceEdge>, 4> face_edges(std::span<const std::vector<Vec2>> profiles,
                                                  double bin_mm, double height_tolerance_mm);

/// What the scan lines show along a line across a face where two smaller boxes would meet (a
/// seam): the line at `offset_mm` across the face's axis `axis` (0: u = offset, running along v;
/// 1: v = offset, along u). Every image row (one scan line of a sweep) that crosses the line
/// inside the face (not within end_margin_mm of its ends) is one crossing: the row's two
/// consecutive valid pixels within band_mm of the line on either side of it. A crossing is
/// clean when those two pixels are neighbouring columns on the face plane (within
/// tolerance_mm) and no pixel of the row within the band lies more than dip_mm below the plane;
/// otherwise it shows a gap (a dip, a missing or removed pixel, a step). A row whose pixel on
/// either side of the line lies more than occluder_mm in front of the plane does not see the
/// face there (something nearer the sensor hides it; no joint puts a pixel in front of the
/// face): hidden, not a crossing. Searched within the image window of `evidence`'s region.
///
/// A clean crossing refutes a joint only where a joint would have shown: a beam sees into a
/// joint of width g only as far as its ray gets before meeting a wall (g times the ray's slope
/// across the joint: a few mm for a 1 mm joint seen 5 deg off the vertical across it), and only
/// with the part of its footprint over the joint. A clean crossing is decisive when a joint of
/// min_joint_mm along the line, wherever it lies among the beams (joint_dip_mm), would dip the
/// deepest beam at least dip_mm + dip_margin_mm below the plane, with what lies under the joint
/// no deeper than `joint_depth_mm` (the touching boxes' height: what they stand on).
struct SeamEvidence {
  int crossings = 0;  ///< rows crossing the line inside the face
  int clean = 0;      ///< ... continuous on the face plane across it
  int gaps = 0;       ///< ... with a dip, a hole or a step at it
  int decisive = 0;   ///< clean crossings where a joint of min_joint_mm would have dipped
  int hidden = 0;     ///< rows crossing it where something in front of the face hides it
};
struct SeamConfig {
  double band_mm = 15.0;
  double end_margin_mm = 15.0;
  double tolerance_mm = 12.0;
  double dip_mm = 20.0;
  double occluder_mm = 30.0;  ///< a pixel this far in front of the plane hides the face
  /// The narrowest joint between touching boxes that a decisive crossing must show, mm.
  double min_joint_mm = 1.0;
  /// A decisive crossing's predicted dip exceeds dip_mm by this (3 sigma of the range noise).
  double dip_margin_mm = 15.0;
  /// Width of a beam's footprint in beam spacings (an LMS2xx: 0.25 deg divergence at 0.25 deg
  /// steps; neighbouring footprints touch).
  double footprint_beams = 1.0;
};
SeamEvidence seam_evidence(const OrganizedCloud& cloud, const FaceFrame& face,
                           const BoxEvidence& evidence, int axis, double offset_mm,
                           const SensorRays& rays, double joint_depth_mm, const SeamConfig& config);

/// The dip (mm, mean over its footprint) of the deepest beam over a joint of width joint_mm, in
/// the worst case of where the joint lies among the beams: footprints footprint_mm wide across
/// the joint, side by side every footprint_mm; a ray entering the joint at distance s from the
/// wall it moves toward reaches s * depth_per_mm below the face (the ray's slope across the
/// joint; infinity for rays along its walls), at most depth_mm (the floor of the joint).
double joint_dip_mm(double joint_mm, double footprint_mm, double depth_per_mm, double depth_mm);

/// What the image shows across a side of a face that no drop backs: whether the face is seen up
/// to where something nearer the sensor hides it (the occlusion shadow of a taller neighbour, an
/// overhang, a box standing on it) and how far the face could reach under that occluder. Every
/// valid pixel of the window is placed where its ray crosses the face plane; within the side's
/// extent (bins of bin_mm along it) it is a face sample (on the plane), an occluder (in front of
/// it: the plane there is hidden) or a look past the plane (behind it: nothing of the face is
/// where its ray crossed). A bin is hidden when occluders follow its last face sample without a
/// gap and without a look past the plane up to the side and gap_mm beyond, with no face sample
/// there; a bin where a look past the plane follows the face within band_mm of the side is an
/// edge; a bin whose face ends earlier with a look past the plane ends short (the face is
/// shorter than the hypothesis).
struct HiddenSideConfig {
  double face_tolerance_mm = 15.0;  ///< |distance to the plane| of a face sample
  double occluder_mm = 20.0;        ///< an occluder lies at least this far in front of the plane
  double behind_mm = 20.0;          ///< a look past the plane lands at least this far behind it
  double inside_mm = 200.0;         ///< samples from this far inside the side ...
  double reach_mm = 150.0;          ///< ... to this far outside it
  double band_mm = 15.0;            ///< an edge within this inside the side backs it
  double outward_mm = 6.0;          ///< the side's pose uncertainty outward
  double gap_mm = 25.0;             ///< largest gap between successive crossings of the occluder
  double bin_mm = 20.0;             ///< bins along the side
  double corner_margin_mm = 10.0;   ///< the side's ends left out (the adjacent sides' pixels)
  int window_px = 30;               ///< the evidence region's image window grown by this
  double min_fraction = 0.8;        ///< hidden + edge bins of all bins for a hidden side
  /// What bounds the face beyond the side: the open_samples-th nearest look past the plane at
  /// least open_depth_mm behind it (one mixed or noisy pixel must not fix the extent).
  double open_depth_mm = 40.0;
  int open_samples = 3;
};
struct HiddenSide {
  int bins = 0, hidden_bins = 0, edge_bins = 0, short_bins = 0;
  int face_samples = 0, occluder_samples = 0, behind_samples = 0;
  /// Farthest face sample of a hidden or edge bin, mm outside the side (<= outward_mm): the face
  /// reaches at least this far.
  double face_end_mm = -1e300;
  /// The open_samples-th nearest clear look past the plane beyond the side (offset > outward_mm,
  /// within reach_mm): the face ends before it. nullopt: none within reach (it may reach farther).
  std::optional<double> open_until_mm;
  /// Hidden by an occluder: no short bin, some hidden bins, hidden + edge >= min_fraction.
  bool hidden = false;
};
/// `side` as BoxEvidence::side_support (0..3 = -a, +a, -b, +b of the face); `rays` the sensor's.
HiddenSide hidden_side(const OrganizedCloud& cloud, const FaceFrame& face,
                       const BoxEvidence& evidence, int side, const SensorRays& rays,
                       const HiddenSideConfig& config);

/// What the image shows of a box's side wall: the box face below side `side` of the grasp face
/// (0..3 as BoxEvidence::side_support), when it faces the sensor (its plane seen at least
/// min_view_deg off the ray to its centre). Every valid pixel of the evidence window whose ray
/// crosses the wall's plane within the side's extent (without corner_margin_mm at each end), from
/// the top edge to below_mm below the box's height, goes to a bin of bin_mm along the side: on the
/// wall (within on_wall_mm of its plane), at its own depth below the top edge (along a ray grazing
/// the wall the range noise moves a point along it, little off it), or at least behind_mm behind
/// the plane: a look past the wall where the ray crossed the plane (nothing of the wall there),
/// that depth moved down by the change a wall side_error_mm farther in would make (a ray
/// grazing the wall at angle a crosses it 1 / tan(a) mm deeper per mm). Pixels in front of the
/// wall (what lies outside the box) say nothing about it.
struct WallConfig {
  double on_wall_mm = 5.0;
  double behind_mm = 20.0;
  double side_error_mm = 3.0;
  double max_gap_mm = 60.0;  ///< wall samples followed down from the top edge with gaps up to this
  double bin_mm = 20.0;
  double corner_margin_mm = 10.0;
  double below_mm = 150.0;
  double min_view_deg = 2.0;
  int window_px = 30;
};
/// The wall in one bin, followed down from its top edge.
struct WallBin {
  int wall_samples = 0;      ///< on the wall, from the top edge down with gaps <= max_gap_mm
  double seen_to_mm = -1.0;  ///< the deepest of them (mm below the top edge; -1 when none)
  /// The shallowest look past the wall deeper than seen_to_mm: the wall ends above it here.
  std::optional<double> ends_before_mm;
};
/// Empty when the wall does not face the sensor or the evidence has no region.
std::vector<WallBin> wall_extent(const OrganizedCloud& cloud, const OrientedBox& box,
                                 const BoxEvidence& evidence, int side, const SensorRays& rays,
                                 const WallConfig& config);

/// Where the face really ends across side `side` (mm outside the side as placed; 0 = there): the
/// edge position that the fewest ray crossings within range_mm of the side contradict (face
/// samples beyond it, looks past the plane before it), the middle of the positions where that
/// count is least. The crossings are exact whatever the range noise (on the plane, a point is
/// where its ray meets it). nullopt with fewer than min_samples face samples or looks past the
/// plane.
std::optional<double> side_offset(const OrganizedCloud& cloud, const FaceFrame& face,
                                  const BoxEvidence& evidence, int side, const SensorRays& rays,
                                  const HiddenSideConfig& config, double range_mm, int min_samples);

/// Per pixel of `cloud`: the length of its ray (from rays.origin_for(p) to p, mm; 0 for invalid
/// pixels), which measure_box needs of every pixel it classifies: computed once per cloud for all
/// its hypotheses. `parallel`: the lower half of the rows on a second thread (split_rows.hpp).
std::vector<double> ray_lengths(const OrganizedCloud& cloud, const SensorRays& rays,
                                bool parallel = false);

/// `cloud` and `rays` are in the detection frame (z up).
/// seed_pixel is (col, row). `lengths`: ray_lengths(cloud, rays), or empty (computed per pixel;
/// the same result). `limits`: stop at the first failed limit (see EvidenceLimits); nullptr =
/// measure everything.
BoxEvidence measure_box(const OrganizedCloud& cloud, const OrientedBox& box, const Vec2& seed_pixel,
                        const SensorRays& rays, const EvidenceConfig& config, EvidenceWorkspace& ws,
                        std::span<const double> lengths = {},
                        const EvidenceLimits* limits = nullptr);

}  // namespace depal::algo
