#pragma once
// The 2D layer-mode perception of paper 001 on one polar scan: valid beams to points, scan-line
// segmentation, convex 90-degree corners. Pure computation: no I/O. All output in the scanner
// frame (x along the 0-degree beam, y toward positive angles), mm.

#include <vector>

#include "depal/algorithms/corners.hpp"
#include "depal/algorithms/scan_line.hpp"
#include "depal/geometry/scan.hpp"

namespace depal::algo {

struct LayerScanConfig {
  ScanLineConfig segmentation;
  CornerConfig corners;
  /// The configuration of one method (paper or robust) with its defaults for an LMS200.
  static LayerScanConfig for_method(SegmentationMethod method);
};

struct LayerScanResult {
  std::vector<Vec2> points_sensor;  ///< the valid beams' end points, in scan order
  std::vector<int> beam_index;      ///< beam index (into PolarScan::beams) of each point
  std::vector<double> range_mm;     ///< measured range of each point (its beam's range_mm)
  ScanLineResult segmentation;      ///< segment first/last index into points_sensor
  std::vector<Corner> corners;
  std::vector<RefusedCorner> refused_corners;  ///< corner candidates refused, with the reason
  double corners_us = 0.0;                     ///< corner detection time (microseconds)
  double total_us = 0.0;                       ///< points + segmentation + corners (microseconds)
};

/// The segmentation's 2 (R + E) smoothness test uses the measured ranges (see
/// segment_scan_line). Allocation-free once `workspace` and `out` have grown to the scan's size.
void analyse_layer_scan(const PolarScan& scan, const LayerScanConfig& config,
                        ScanLineWorkspace& workspace, LayerScanResult& out);
LayerScanResult analyse_layer_scan(const PolarScan& scan, const LayerScanConfig& config);

}  // namespace depal::algo
