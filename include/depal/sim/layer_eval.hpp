#pragma once
// The Table 1 protocol of paper 001 on simulated layer scans: detected corners against the
// simulator's truth corners (corner magnitude, side orientation and position errors, recall,
// false corners).
//
// Which truth corners count follows the corner contract (a convex box corner with both sides
// seen over at least 60 mm), with "seen" measured on the simulated scanner's beams
// (TruthCorner::seen_mm), never on what a detector manages. Every truth corner falls into
// exactly one TruthClass; the result reports each class.

#include <vector>

#include "depal/algorithms/corners.hpp"
#include "depal/sim/layer_scene.hpp"

namespace depal::sim {

struct CornerEvalConfig {
  double match_distance_mm = 30.0;  ///< a detection matches a truth corner within this distance
  double min_seen_mm = 60.0;        ///< the corner contract: both sides seen at least this long
  /// Truth corners whose shorter seen side is within this band of min_seen_mm are "don't care"
  /// (neither a miss when not found nor a false corner when found): a detector measures a side
  /// to its last point, whose range error (5 mm noise and 10 mm quantisation, ~5.8 mm 1 sigma)
  /// lies along a side seen at grazing incidence, so +-10 mm is ~2 sigma. 0 = strict.
  double boundary_band_mm = 10.0;
  /// Truth corners with a side observed by fewer beams are "don't care": fewer than 3 points
  /// cannot show that a side is a line (any two points are collinear; 3 is the paper's own
  /// smallest fit, eq. 5). 0 = strict.
  int min_beams = 3;
};

/// What a truth corner is to the evaluator (first matching rule, in this order).
enum class TruthClass {
  kShortSide,     ///< a side visible < min_seen - band, or seen < that by >= min_beams beams:
                  ///< not a corner of the contract; a detection of it is a false corner
  kFewBeams,      ///< a side observed by < min_beams beams: don't care
  kBoundaryBand,  ///< shorter seen side within boundary_band_mm of min_seen_mm: don't care
  kCounted,       ///< required: a miss when not found
};

/// Mean and standard deviation of one error.
struct ErrorStat {
  double mean = 0.0, stddev = 0.0;
  int count = 0;
};

struct CornerEvalResult {
  int scans = 0;
  int truth_corners = 0;          ///< TruthClass::kCounted corners
  int short_side = 0;             ///< TruthClass::kShortSide truth corners
  int few_beams = 0;              ///< TruthClass::kFewBeams truth corners
  int boundary_band = 0;          ///< TruthClass::kBoundaryBand truth corners
  int detected = 0;               ///< all reported corners
  int matched = 0;                ///< counted truth corners found
  int ignored_few_beams = 0;      ///< detections matched to kFewBeams truth corners
  int ignored_boundary_band = 0;  ///< detections matched to kBoundaryBand truth corners
  int false_corners = 0;          ///< detections matching no truth corner or a kShortSide one
  int false_short_side = 0;       ///< of false_corners: those on a kShortSide truth corner
  int dont_care() const { return few_beams + boundary_band; }
  int ignored() const { return ignored_few_beams + ignored_boundary_band; }
  double recall() const { return truth_corners ? double(matched) / truth_corners : 1.0; }
  /// False corners as a fraction of the reported corners.
  double false_rate() const { return detected ? double(false_corners) / detected : 0.0; }
  ErrorStat magnitude_deg;       ///< |magnitude - 90|
  ErrorStat orientation_deg;     ///< mean over both sides of |side direction error|
  ErrorStat x_mm, y_mm;          ///< |x error|, |y error| in the sensor frame
  ErrorStat distance_mm;         ///< corner position distance
  double max_distance_mm = 0.0;  ///< worst corner position distance
};

/// Accumulates detections scan by scan.
class CornerEvaluator {
 public:
  explicit CornerEvaluator(CornerEvalConfig config = {}) : config_(config) {}
  TruthClass classify(const TruthCorner& t) const;
  void add(const std::vector<TruthCorner>& truth, const std::vector<algo::Corner>& detected);
  CornerEvalResult result() const;

 private:
  CornerEvalConfig config_;
  CornerEvalResult counts_;
  std::vector<double> magnitude_, orientation_, x_, y_, distance_;
};

}  // namespace depal::sim
