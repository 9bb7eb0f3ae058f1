#pragma once
// The Table 1 protocol of paper 001 on simulated layer scans: detected corners against the
// simulator's truth corners (corner magnitude, side orientation and position errors, recall,
// false corners).

#include <vector>

#include "depal/algorithms/corners.hpp"
#include "depal/sim/layer_scene.hpp"

namespace depal::sim {

struct CornerEvalConfig {
  double match_distance_mm = 30.0;  ///< a detection matches a truth corner within this distance
  double min_seen_mm = 60.0;        ///< the corner definition: both sides seen at least this long
  /// Truth corners whose shorter seen side is within this band of min_seen_mm are "don't care":
  /// neither a miss when not found nor a false corner when found (0 = strict).
  double boundary_band_mm = 10.0;
  /// Truth corners with a side hit by fewer beams (central rays) are also "don't care": a side
  /// seen at grazing incidence carries too few points for a line (0 = strict).
  int min_beams = 10;
  /// ... and so are truth corners with a side seen at an incidence above this (deg; the angle
  /// between the side's normal and the beam to the middle of its seen part; >= 90 = strict).
  double max_incidence_deg = 75.0;
};

/// Mean and standard deviation of one error.
struct ErrorStat {
  double mean = 0.0, stddev = 0.0;
  int count = 0;
};

struct CornerEvalResult {
  int scans = 0;
  /// Required truth corners: shorter side >= min_seen + band and each side hit by >= min_beams.
  int truth_corners = 0;
  int detected = 0;        ///< all reported corners
  int matched = 0;         ///< required truth corners found
  int ignored = 0;         ///< detections matched to don't-care truth corners
  int dont_care = 0;  ///< truth corners in the boundary band, with too few beams or grazing
  int false_corners = 0;   ///< detections matching no truth corner, or one with short sides
  double recall() const { return truth_corners ? double(matched) / truth_corners : 1.0; }
  /// False corners as a fraction of the reported corners.
  double false_rate() const { return detected ? double(false_corners) / detected : 0.0; }
  ErrorStat magnitude_deg;    ///< |magnitude - 90|
  ErrorStat orientation_deg;  ///< mean over both sides of |side direction error|
  ErrorStat x_mm, y_mm;       ///< |x error|, |y error| in the sensor frame
  ErrorStat distance_mm;      ///< corner position distance
  double max_distance_mm = 0.0;  ///< worst corner position distance
};

/// Accumulates detections scan by scan.
class CornerEvaluator {
 public:
  explicit CornerEvaluator(CornerEvalConfig config = {}) : config_(config) {}
  void add(const std::vector<TruthCorner>& truth, const std::vector<algo::Corner>& detected);
  CornerEvalResult result() const;

 private:
  CornerEvalConfig config_;
  CornerEvalResult counts_;
  std::vector<double> magnitude_, orientation_, x_, y_, distance_;
};

}  // namespace depal::sim
