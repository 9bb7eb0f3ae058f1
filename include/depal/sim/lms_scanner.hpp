#pragma once
// SICK LMS2xx-style 2D time-of-flight line scanner model. Seeded and deterministic: the same
// config, scene, poses and call sequence give the same beams.
//
// The scan plane is the sensor's x-y plane; beam i points along
// (cos a_i, sin a_i, 0) in the sensor frame with a_i = start_angle + i * step.

#include <cstdint>
#include <random>

#include "depal/geometry/scan.hpp"
#include "depal/sim/scene.hpp"

namespace depal::sim {

struct LmsConfig {
  double start_angle_deg = -50.0;  ///< angle of the first beam (paper 001: alpha = 50 deg)
  double step_deg = 0.25;          ///< angular step: 0.25, 0.5 or 1 deg on an LMS2xx
  int beam_count = 401;            ///< beams per scan; field of view = (count - 1) * step <= 180
  double resolution_mm = 10.0;     ///< range quantisation (LMS200 mm mode: 10 mm)
  double random_error_mm = 5.0;    ///< 1-sigma Gaussian range noise
  double bias_mm = 0.0;            ///< systematic range offset added to every return
  double max_range_mm = 8000.0;    ///< beyond this: no return
  double min_range_mm = 50.0;      ///< closer than this: no return
  /// Full beam divergence (deg): the footprint over which mixed pixels form at jump edges.
  double beam_divergence_deg = 0.25;
  int footprint_samples = 5;  ///< sub-rays across the footprint (1 = ideal thin beam)
  /// A return needs at least this fraction of the footprint's energy (sub-rays hitting).
  double min_return_fraction = 0.5;
  double dropout_probability = 0.0;  ///< independent chance that a beam gives no return
  std::uint64_t seed = 1;

  /// Angle (rad) of footprint sub-ray `sub` (0 .. footprint_samples - 1) from the beam's axis.
  double footprint_offset_rad(int sub) const;

  /// LMS200 of paper 001: 0.25 deg over 100 deg, 10 mm resolution, 5 mm random error.
  static LmsConfig lms200_paper();
  /// Throws std::invalid_argument naming the first bad field.
  void validate() const;
};

class LmsScanner {
 public:
  explicit LmsScanner(LmsConfig config);

  const LmsConfig& config() const { return config_; }

  /// One scan with the sensor at T_world_sensor.
  PolarScan scan(const Scene& scene, const Iso3& T_world_sensor);

  /// Noise-free range of the central ray of each beam (ground truth; NaN = nothing hit).
  PolarScan scan_ideal(const Scene& scene, const Iso3& T_world_sensor) const;

 private:
  LmsConfig config_;
  std::mt19937_64 rng_;
};

}  // namespace depal::sim
