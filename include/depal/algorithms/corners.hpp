#pragma once
// Convex 90-degree box corners from a segmented scan line (paper 001, section 2.3). Pure
// computation: no I/O.
//
// A corner is reported between two consecutive segments when: the crease strength is within
// right_angle_tolerance_deg of 90 deg, the two meet (paper: jump strength at most max_jump_mm, a
// crease and not a step; robust: the facing segment ends are close), the corner is convex (the box
// lies between its two sides: each side's far end lies behind the other side's line, normals facing
// the sensor) and both sides are seen over at least min_side_mm from the corner (robust: along the
// local side fits). Frame: that of the points (the scanner frame for layer scans), mm.
//
// kRobust also hypothesises a corner at every other end of a well-supported segment: the other
// side is read off the raw points past that end as the line perpendicular to the segment (only
// its offset is estimated), so a side seen at grazing incidence by 3-8 widely spaced beams, which
// the segmentation drops or merges with mixed pixels, needs no line fit of its own. Every robust
// corner then passes a free-space test (beams returning from behind a claimed side cut it back:
// the box cannot be where they went through) and a line test (each side's points lie on its
// line within their range noise along the beams, which a run of mixed pixels does not).

#include <array>
#include <vector>

#include "depal/algorithms/scan_line.hpp"

namespace depal::algo {

struct CornerConfig {
  /// kPaper: the corner is the edge position of eq. (3)/(4) (midpoint of the two edge points);
  /// kRobust: the intersection of the two fitted lines, which must lie near both segments' ends.
  SegmentationMethod method = SegmentationMethod::kRobust;
  double min_side_mm = 60.0;                ///< both sides seen over at least this length
  double right_angle_tolerance_deg = 10.0;  ///< |crease - 90 deg| at most this
  /// kRobust with square_fit: the two free local fits must also be square within their own
  /// uncertainty:
  /// (crease - 90 deg)^2 <= square_sigmas^2 (var1 + var2 + square_allowance_deg^2), var = a
  /// fit's direction variance (orthogonal variance of a point / scatter along the side). A
  /// well-measured side 9 deg off square is two faces or a run through several boxes, not a
  /// box corner, even though it passes the paper's 10 deg tolerance; the allowance covers real
  /// cartons' corners (not exactly 90 deg).
  double square_sigmas = 3.0;
  double square_allowance_deg = 1.0;
  /// kPaper: jump strength at most this (mm): 2 (R + E) of the LMS200.
  double max_jump_mm = 30.0;
  /// kRobust: the segments' facing ends at most this far apart, and the line intersection at
  /// most this far from each of them (mm).
  double max_end_gap_mm = 40.0;
  /// kRobust: each side needs at least this many points on its local line (see below): fewer
  /// than 3 cannot show that a side is a line.
  int min_side_points = 3;
  /// kRobust: 1-sigma range error of one beam (mm): random error and quantisation,
  /// sqrt(E^2 + R^2 / 12) (5.8 mm for the LMS200). Orthogonal to a side seen at incidence i it
  /// is range_sigma_mm * cos(i): small on a side seen at grazing incidence.
  double range_sigma_mm = 5.8;
  /// kRobust: each side is refitted locally: from the corner outward, points join while they
  /// lie within local_sigmas orthogonal sigmas (at least local_floor_mm) of the line through
  /// the points before them; two misses in a row on the same side of the line end the side. So a
  /// grazing side stops where the face ends (e.g. at the gap to the next box of a row) instead of
  /// averaging a row of nearly collinear faces.
  double local_sigmas = 3.0;
  double local_floor_mm = 1.5;
  /// kRobust: sides and position from a joint fit of two perpendicular lines (the box is a
  /// cuboid), each side weighted by 1 / (orthogonal variance + local_floor_mm^2);
  /// magnitude_rad still compares the two independent local fits.
  bool square_fit = true;
  /// kRobust: a corner is also hypothesised at every segment end that forms no edge corner,
  /// when the local side fit there has at least this many points (a well-supported side); its
  /// other side is read off the points past that end as the line perpendicular to it (see
  /// detect_corners).
  int min_long_side_points = 5;
  /// kRobust: a corner is refused when a beam whose ray enters the claimed box (through one of
  /// its two sides, within their seen lengths) returns from farther than that entry by more
  /// than this (mm): the beam went through where the box would be. 2 (R + E) for the LMS200.
  double see_through_mm = 30.0;
  /// kRobust: at least half of each side's points must lie within line_sigmas of the side's
  /// (joint-fit) line, one point's sigma being sqrt((range_sigma_mm * cos i)^2 +
  /// line_floor_mm^2) (mm): the points of a real face scatter along their beams by the range
  /// error, while a straight run of a mixed pixel and returns from two surfaces at grazing
  /// incidence (straight across itself within local_floor_mm) is off by tens of mm along the
  /// beams. line_floor_mm covers the footprint's smear of a return on a face seen at 1-2 deg.
  double line_sigmas = 4.0;
  double line_floor_mm = 0.5;
};

/// Why a corner candidate was refused (diagnostics; kNone for a reported corner).
enum class CornerRefusal {
  kNone,
  kJump,        ///< kPaper: jump strength above max_jump_mm
  kEndGap,      ///< the segments' facing ends or their lines' intersection too far apart
  kNotConvex,   ///< a side's far end not behind the other side, or a face turned away
  kShortSide,   ///< a side seen over less than min_side_mm from the corner
  kFewPoints,   ///< a side with fewer than min_side_points consistent points
  kNotSquare,   ///< the free local fits not within right_angle_tolerance_deg of 90 deg
  kOffSides,    ///< the corner not where the sides begin (max_end_gap_mm + a point spacing)
  kSeeThrough,  ///< beams return from behind the claimed box's sides (see_through_mm)
  kNotALine,    ///< a side's points off its line along their beams by more than the range noise
  kDuplicate,   ///< the same corner as one already reported (from its other side)
};
const char* to_string(CornerRefusal reason);

/// A refused candidate: the segments (scan order; -1 when a side is in no segment), where it
/// was tested (mm, frame of the points) and why it was refused.
struct RefusedCorner {
  int left_segment = -1;
  int right_segment = -1;
  Vec2 position = Vec2::Zero();
  CornerRefusal reason = CornerRefusal::kNone;
};

struct Corner {
  Vec2 position = Vec2::Zero();  ///< mm, frame of the points
  /// atan2 directions from the corner along each side (robust: of the joint square fit)
  std::array<double, 2> side_rad{};
  std::array<double, 2> side_length_mm{};  ///< seen length of each side from the corner
  double magnitude_rad = 0.0;              ///< angle between the two independently fitted sides
  /// Segments (scan order) forming the sides; for a corner found at a side's end (kRobust),
  /// -1 when the other side lies in no segment.
  int left_segment = 0;
  int right_segment = 0;
  double jump_mm = 0.0;     ///< jump strength of the edge (0 for a corner found at a side's end)
  double crease_deg = 0.0;  ///< crease strength of the edge (kRobust: of the local side fits)
};

/// Corners in scan order, written to `out` (cleared first). `points` are the segmented points.
/// `refused` (optional, cleared first) receives every candidate that was tested and refused,
/// with the reason (edges whose crease is far from 90 deg are no candidates).
void detect_corners(std::span<const Vec2> points, const ScanLineResult& segmentation,
                    const CornerConfig& config, std::vector<Corner>& out,
                    std::vector<RefusedCorner>* refused = nullptr);
std::vector<Corner> detect_corners(std::span<const Vec2> points, const ScanLineResult& segmentation,
                                   const CornerConfig& config);

}  // namespace depal::algo
