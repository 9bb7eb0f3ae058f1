#pragma once
// Scan-line approximation (paper 001, after Jiang & Bunke): noise-adaptive split-and-merge of an
// ordered 2D point sequence into straight segments, with jump and crease edge strengths between
// neighbours. Used for the 2D layer scans and, row by row and column by column, for 2.5D range
// images (paper 000). Pure computation: no I/O.
//
// Points are in any 2D frame in mm (the scanner plane for 2D scans; (position along the line,
// height) profiles for range images), ordered along the scan. Callers pass valid points only and
// keep their own index map.
//
// Stages (the rows of the paper's Table 2):
//   1. quality: rho = mean RMSE of 3-point line fits over smooth points, eq. (5); a point is not
//      smooth when its two neighbours differ in depth by more than 2 (R + E);
//   2. split: recursive Duda-Hart split with T_split = rho + R (robust: see below);
//   3. approximation: least-squares refit of every segment;
//   4. merge: neighbours whose normals differ by less than AON are merged and refitted;
//   5. edges: jump (eq. 3) and crease (eq. 4) strengths between consecutive segments.
//
// kRobust keeps these stages and adds: mixed-pixel / outlier rejection before the split (a point
// far from the extrapolations of both neighbour pairs), a split threshold that also covers the
// measured noise (quantisation + random error), an iteratively trimmed refit, a minimum segment
// support with growth of the neighbours over dropped fragments, and a merge test on the union's
// residuals instead of a fixed AON (short fragments have uncertain directions; parallel faces at
// different depths must not merge).

#include <chrono>
#include <span>
#include <vector>

#include "depal/geometry/fit.hpp"

namespace depal::algo {

enum class SegmentationMethod {
  kPaper,   ///< the paper's algorithm exactly (rho from 3-point fits, T_split = rho + R, ...)
  kRobust,  ///< the paper's structure hardened against quantisation, noise and mixed pixels
};

/// What the "y value" (depth) of a point is, for the 2 (R + E) discontinuity test and the jump
/// edge strength.
enum class DepthAxis {
  kRange,  ///< distance from the origin: points in a line scanner's frame (sensor at origin)
  kY,      ///< the y coordinate: (position, depth) profiles
};

struct ScanLineConfig {
  SegmentationMethod method = SegmentationMethod::kRobust;
  double resolution_mm = 10.0;          ///< R: the sensor's range resolution (vendor figure)
  double random_error_mm = 5.0;         ///< E: the sensor's random error (vendor figure)
  double merge_angle_deg = 2.0;         ///< AON: merge neighbours whose normals differ by less
  DepthAxis depth = DepthAxis::kRange;  ///< how a point's depth is measured
  /// kRobust only: segments with fewer supporting points are dropped (noise, mixed pixels).
  int min_support = 5;
  /// kRobust only: segments shorter than this (mm, end to end) are dropped as fragments.
  double min_length_mm = 30.0;
  /// kRobust only: T_split >= split_sigmas * (robust noise sigma, orthogonal, mm).
  double split_sigmas = 4.0;
  /// kRobust only: T_split >= split_floor_errors * (R + E): a chord between two noisy,
  /// quantised end points is itself off by up to ~R + E, so a smaller threshold splits noise.
  /// 0 here (range-image profiles); the layer scans use 2 (LayerScanConfig::for_method).
  double split_floor_errors = 0.0;
  /// kRobust only: refit drops points farther than trim_sigmas * sigma (mm) from the line.
  double trim_sigmas = 3.0;
  /// kRobust only: neighbours whose normals differ by less than this (deg) are merge candidates;
  /// they merge when the trimmed union keeps >= 95 % of the points and its RMS residual is at
  /// most merge_rms_ratio times the pooled RMS of the two parts.
  double merge_candidate_deg = 30.0;
  double merge_rms_ratio = 1.1;
  /// kRobust only: no merge across a gap wider than this many mean point spacings.
  double merge_gap_spacings = 4.0;
  /// Run the quality stage's windows four at a time with 256-bit AVX where the CPU has it
  /// (checked at run time). false forces the two-lane SSE2 path. Both give the same results bit
  /// for bit; the switch exists so that both paths can be tested on one machine.
  bool use_avx = true;
  /// Measure each stage's time (ScanLineResult::timing). Off: timing stays zero and no clock is
  /// read (a range image segments ~1000 short profiles, where six clock reads per profile cost
  /// ~2 % of the edge stage).
  bool stage_timings = true;
};

struct ScanLineSegment {
  int first = 0;  ///< index of the first input point of the segment
  int last = 0;   ///< index of the last input point (inclusive)
  /// Final fitted line; its normal points toward the sensor (against the depth direction).
  Line2 line;
  Vec2 start = Vec2::Zero();  ///< first supporting point projected onto the line
  Vec2 end = Vec2::Zero();    ///< last supporting point projected onto the line
  int support = 0;            ///< points used in the final fit
  double length_mm() const { return (end - start).norm(); }
};

struct ScanLineEdge {
  int left = 0;                  ///< index into segments of the segment before the edge
  int right = 0;                 ///< index into segments of the segment after the edge (left + 1)
  Vec2 position = Vec2::Zero();  ///< edge location (midpoint of the two edge points)
  double jump_mm = 0.0;          ///< jump edge strength, eq. (3), along the depth direction
  double crease_deg = 0.0;       ///< crease edge strength, eq. (4): angle between the normals
};

struct ScanLineTimings {  ///< microseconds per stage (the split of Table 2)
  double quality_us = 0, split_us = 0, approximation_us = 0, merge_us = 0, edges_us = 0,
         total_us = 0;
};

struct ScanLineResult {
  std::vector<ScanLineSegment> segments;  ///< in scan order
  std::vector<ScanLineEdge> edges;        ///< between consecutive segments
  double rho_mm = 0.0;                    ///< image quality measure rho, eq. (5)
  double t_split_mm = 0.0;                ///< split threshold used
  double noise_sigma_mm = 0.0;  ///< kRobust: robust orthogonal noise estimate (0 for kPaper)
  int smooth_points = 0;        ///< N_p: points that entered the rho estimate
  /// Robust method: input points in no segment's final fit (mixed pixels, outliers, fragments).
  int rejected_points = 0;
  ScanLineTimings timing;
};

/// Reusable scratch buffers: pass the same workspace (and result) to repeated calls so the hot
/// path does not allocate once the buffers have grown. Not shared between threads.
struct ScanLineWorkspace {
  std::vector<int> kept;                   ///< indices of the points that survived rejection
  std::vector<double> kept_x, kept_y;      ///< those points' coordinates (robust split)
  std::vector<double> x, y;                ///< per input point: its coordinates (split, fits)
  std::vector<double> depth;               ///< per input point: |p| when no ranges are given
  std::vector<char> usable;                ///< per input point: survived the rejection stage
  std::vector<double> weights;             ///< per point in the current fit's range: 1 in, 0 out
  std::vector<double> usable_weight;       ///< per input point: 1 = usable, 0 = rejected
  std::vector<double> scratch;             ///< noise samples for the robust sigma
  std::vector<std::pair<int, int>> stack;  ///< split recursion (positions in `kept`)
  std::vector<std::pair<int, int>> spans;  ///< split result (positions in `kept`, inclusive)
  /// analyse_layer_scan: per beam index, the angle (rad) of the last scan and its unit
  /// direction (cos, sin); successive scans of one scanner reuse them.
  std::vector<double> beam_angle;
  std::vector<Vec2> beam_direction;
};

/// Segments `points`; allocation-free once `workspace` and `out` have grown.
void segment_scan_line(std::span<const Vec2> points, const ScanLineConfig& config,
                       ScanLineWorkspace& workspace, ScanLineResult& out);

/// As above, with the points' measured ranges (mm, ranges_mm[i] for points[i], as a line
/// scanner returned them; empty = none) as the depths of the 2 (R + E) test of DepthAxis::kRange
/// (kY ignores them). The test then decides on the measured data: a step of 10 mm quantised
/// ranges of exactly 2 (R + E) = 30 mm is smooth, while |p| of the same points lands on either
/// side of 30 mm by rounding. Throws std::invalid_argument unless one range per point or none.
/// Returns the time at which the last stage (edges) ended, so that a caller timing its next
/// stage from there needs no clock read of its own (one costs ~50 ns here, ~0.6 % of a scan);
/// the clock's epoch when config.stage_timings is off.
std::chrono::steady_clock::time_point segment_scan_line(std::span<const Vec2> points,
                                                        std::span<const double> ranges_mm,
                                                        const ScanLineConfig& config,
                                                        ScanLineWorkspace& workspace,
                                                        ScanLineResult& out);

ScanLineResult segment_scan_line(std::span<const Vec2> points, const ScanLineConfig& config);

}  // namespace depal::algo
