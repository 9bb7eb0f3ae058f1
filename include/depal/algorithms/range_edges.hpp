#pragma once
// Scan-line approximation edge detection on a 2.5D range image (paper 000, section 2.2): every
// row and every column of the organized cloud becomes a 2D profile (position along the line,
// depth along the viewing direction) that algo::segment_scan_line splits into straight segments;
// the points at strong jump and crease edges between consecutive segments are edge pixels.

#include <cstdint>
#include <optional>
#include <vector>

#include "depal/algorithms/scan_line.hpp"
#include "depal/algorithms/sensor_rays.hpp"
#include "depal/geometry/scan.hpp"

namespace depal::algo {

/// Per-pixel edge flags (bits).
enum EdgeFlag : std::uint8_t {
  kRowJump = 1,    ///< jump edge found scanning the pixel's row (near side of the jump)
  kRowCrease = 2,  ///< crease edge found scanning the row
  kColJump = 4,    ///< jump edge found scanning the column
  kColCrease = 8,  ///< crease edge found scanning the column
};

struct EdgeMap {
  int width = 0;
  int height = 0;
  std::vector<std::uint8_t> flags;  ///< width * height, row-major, EdgeFlag bits (0 = no edge)
  bool edge(int row, int col) const { return flags[static_cast<size_t>(row * width + col)] != 0; }
  /// True when this map has one flag per pixel of `cloud` (the stages reading both require it).
  bool matches(const OrganizedCloud& cloud) const {
    return width == cloud.width && height == cloud.height && flags.size() == cloud.points_mm.size();
  }
};

/// Range-dependent noise of a depth camera: its disparity quantisation step and its random error
/// both grow with the square of the range. Per row / column profile the segmentation uses
/// resolution_mm = scan.resolution_mm + resolution_per_m2 * r^2 and random_error_mm =
/// scan.random_error_mm + random_error_per_m2 * r^2, r = the distance (m) from the ray origin to
/// the profile's point at range_quantile of its ranges. Zeros (the default) = constant noise (a
/// line scanner).
struct RangeNoise {
  double resolution_per_m2 = 0.0;    ///< mm per m^2 (Kinect: depth step ~2.9 mm at 1 m)
  double random_error_per_m2 = 0.0;  ///< mm per m^2 (Kinect: 1-sigma ~1.4 mm at 1 m)
  /// Which range of the profile sets its noise (0.5 = median; higher is conservative for the
  /// far end of a profile).
  double range_quantile = 0.5;
  /// A jump edge must also exceed jump_errors * (resolution_mm + random_error_mm) at the
  /// profile's range (the noise of two quantised depths; min_jump_mm alone is a floor).
  double jump_errors = 3.0;
  bool range_dependent() const { return resolution_per_m2 > 0.0 || random_error_per_m2 > 0.0; }
};

struct RangeEdgeConfig {
  ScanLineConfig scan;        ///< segmentation settings (the sensor's resolution and random error)
  RangeNoise noise;           ///< added range-dependent noise (cameras); zero for line scanners
  double min_jump_mm = 25.0;  ///< jump strength (along the depth axis) that makes an edge, mm
  double min_crease_deg = 30.0;  ///< crease strength that makes an edge, degrees
  int min_line_points = 8;       ///< rows/columns with fewer valid pixels are skipped
  /// Runs of up to this many points deeper than both neighbours by min_jump_mm are narrow gaps
  /// (joints between touching boxes): both flanks become jump edge pixels.
  int max_gap_pixels = 3;
  /// The sensor's rays (cloud frame): a profile's depth axis points from the ray origin of its
  /// centroid toward the centroid.
  SensorRays rays;
  /// Scan the columns on a second thread while the rows are scanned, the rows' thread taking
  /// its share of the columns left when done (the result is the same).
  bool parallel = true;
};

struct RangeEdgeResult {
  EdgeMap map;
  int lines_scanned = 0;    ///< rows + columns that were segmented
  int segments = 0;         ///< segments over all lines
  int jump_pixels = 0;      ///< pixels with a jump flag
  int crease_pixels = 0;    ///< pixels with a crease flag and no jump flag
  int rejected_points = 0;  ///< points the segmentation dropped as mixed pixels / outliers
  double rows_us = 0.0;     ///< wall time of the row pass
  /// Wall time of the column pass: from the stage's start until the last column is scanned when
  /// parallel (beside the rows), after the rows otherwise.
  double cols_us = 0.0;
};

/// `cloud` must be expressed with z pointing up (away from the pallet / table), mm.
/// Throws std::invalid_argument when the cloud's size does not match width * height.
RangeEdgeResult detect_range_edges(const OrganizedCloud& cloud, const RangeEdgeConfig& config);

}  // namespace depal::algo
