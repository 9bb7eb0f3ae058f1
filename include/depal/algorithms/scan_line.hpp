#pragma once
// Scan-line approximation (paper 001, after Jiang & Bunke): noise-adaptive split-and-merge of an
// ordered 2D point sequence into straight segments, with jump and crease edge strengths between
// neighbours. Used for the 2D layer scans and, row by row and column by column, for 2.5D range
// images (paper 000). Pure computation: no I/O.
//
// Points are in any 2D frame in mm (the scanner plane for 2D scans; (position along the line,
// height) profiles for range images), ordered along the scan. Callers pass valid points only and
// keep their own index map.

#include <span>
#include <vector>

#include "depal/geometry/fit.hpp"

namespace depal::algo {

enum class SegmentationMethod {
  kPaper,   ///< the paper's algorithm exactly (rho from 3-point fits, T_split = rho + R, ...)
  kRobust,  ///< the paper's structure hardened against quantisation, noise and mixed pixels
};

struct ScanLineConfig {
  SegmentationMethod method = SegmentationMethod::kRobust;
  double resolution_mm = 10.0;   ///< R: the sensor's range resolution (vendor figure)
  double random_error_mm = 5.0;  ///< E: the sensor's random error (vendor figure)
  double merge_angle_deg = 2.0;  ///< AON: merge neighbours whose normals differ by less
};

struct ScanLineSegment {
  int first = 0;  ///< index of the first input point of the segment
  int last = 0;   ///< index of the last input point (inclusive)
  Line2 line;     ///< final fitted line
  Vec2 start = Vec2::Zero();  ///< first supporting point projected onto the line
  Vec2 end = Vec2::Zero();    ///< last supporting point projected onto the line
  int support = 0;            ///< points used in the final fit
  double length_mm() const { return (end - start).norm(); }
};

struct ScanLineEdge {
  int left = 0;   ///< index into segments of the segment before the edge
  int right = 0;  ///< index into segments of the segment after the edge (left + 1)
  Vec2 position = Vec2::Zero();  ///< edge location (midpoint of the two edge points)
  double jump_mm = 0.0;          ///< jump edge strength, eq. (3)
  double crease_deg = 0.0;       ///< crease edge strength, eq. (4)
};

struct ScanLineTimings {  ///< microseconds per stage (the split of Table 2)
  double quality_us = 0, split_us = 0, approximation_us = 0, merge_us = 0, edges_us = 0,
         total_us = 0;
};

struct ScanLineResult {
  std::vector<ScanLineSegment> segments;  ///< in scan order
  std::vector<ScanLineEdge> edges;        ///< between consecutive segments
  double rho_mm = 0.0;      ///< image quality measure rho, eq. (5)
  double t_split_mm = 0.0;  ///< split threshold used
  int smooth_points = 0;    ///< N_p: points that entered the rho estimate
  int rejected_points = 0;  ///< points dropped as mixed pixels / outliers (robust method)
  ScanLineTimings timing;
};

ScanLineResult segment_scan_line(std::span<const Vec2> points, const ScanLineConfig& config);

}  // namespace depal::algo
