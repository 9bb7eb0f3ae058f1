#pragma once
// Mixed-pixel and outlier removal on an organized range image (paper 000, section 2.1; the
// paper cites an amplitude-based method we cannot use on clouds, so this works on geometry only).
//
// A mixed pixel is the average of a near and a far surface: along a row or a column it lies
// between its two neighbours and far from both. An outlier (spike) is far from all of its valid
// 4-neighbours and above all of them. Both become NaN. Isolated pixels (no valid 4-neighbour) are
// removed too. Single-pixel dips are kept: between touching boxes they are the only trace of the
// gap (edge detection uses them).
//
// The cloud must be given with z up (the detection frame).

#include "depal/geometry/scan.hpp"

namespace depal::algo {

struct RangeFilterConfig {
  /// A neighbour closer than this (3D distance, mm) is "consistent" with the pixel. Must exceed
  /// the pixel spacing on steep surfaces plus a few noise sigmas.
  double jump_mm = 30.0;
  /// "Between" test: |p - a| + |p - b| <= between_slack * |a - b| (>= 1).
  double between_slack = 1.15;
  bool remove_spikes = true;    ///< remove pixels far from and above every valid 4-neighbour
  bool remove_isolated = true;  ///< remove pixels without a valid 4-neighbour
  /// Filter the lower half of the rows on a second thread (the result is the same).
  bool parallel = true;
};

struct RangeFilterResult {
  OrganizedCloud cloud;  ///< the input with removed pixels set to NaN (labels kept)
  int valid_in = 0;      ///< valid pixels in the input
  int valid_out = 0;     ///< valid pixels after filtering
  int mixed_removed = 0;
  int spikes_removed = 0;
  int isolated_removed = 0;
  double time_us = 0.0;
};

/// Throws std::invalid_argument when the cloud's size does not match width * height.
RangeFilterResult filter_range_image(const OrganizedCloud& cloud, const RangeFilterConfig& config);
/// The same, filtering `cloud` in place (no copy of the image) and moving it into the result.
RangeFilterResult filter_range_image(OrganizedCloud&& cloud, const RangeFilterConfig& config);

}  // namespace depal::algo
