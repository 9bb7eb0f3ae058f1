#include "depal/sim/lms_scanner.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

namespace depal::sim {

namespace {

Vec3 beam_direction_world(const Iso3& T_world_sensor, double angle_rad) {
  return T_world_sensor.linear() * Vec3(std::cos(angle_rad), std::sin(angle_rad), 0.0);
}

}  // namespace

LmsConfig LmsConfig::lms200_paper() {
  return LmsConfig{};
}

double LmsConfig::footprint_offset_rad(int sub) const {
  const int k = footprint_samples;
  return k == 1 ? 0.0 : deg2rad(beam_divergence_deg) * (static_cast<double>(sub) / (k - 1) - 0.5);
}

void LmsConfig::validate() const {
  auto fail = [](const std::string& what) { throw std::invalid_argument("LmsConfig: " + what); };
  if (!(step_deg > 0.0)) fail("step_deg must be > 0");
  if (beam_count < 2) fail("beam_count must be >= 2");
  if ((beam_count - 1) * step_deg > 180.0 + 1e-9) fail("field of view exceeds 180 deg");
  if (!(resolution_mm >= 0.0)) fail("resolution_mm must be >= 0");
  if (!(random_error_mm >= 0.0)) fail("random_error_mm must be >= 0");
  if (!(max_range_mm > min_range_mm) || !(min_range_mm >= 0.0))
    fail("need 0 <= min_range < max_range");
  if (!(beam_divergence_deg >= 0.0)) fail("beam_divergence_deg must be >= 0");
  if (footprint_samples < 1) fail("footprint_samples must be >= 1");
  if (!(min_return_fraction > 0.0 && min_return_fraction <= 1.0))
    fail("min_return_fraction in (0, 1]");
  if (!(dropout_probability >= 0.0 && dropout_probability <= 1.0))
    fail("dropout_probability in [0, 1]");
}

LmsScanner::LmsScanner(LmsConfig config) : config_(config), rng_(config.seed) {
  config_.validate();
}

PolarScan LmsScanner::scan_ideal(const Scene& scene, const Iso3& T_world_sensor) const {
  PolarScan out;
  out.beams.resize(static_cast<size_t>(config_.beam_count));
  const Vec3 origin = T_world_sensor.translation();
  for (int i = 0; i < config_.beam_count; ++i) {
    Beam& b = out.beams[static_cast<size_t>(i)];
    b.angle_rad = deg2rad(config_.start_angle_deg + i * config_.step_deg);
    const auto hit = raycast(scene, origin, beam_direction_world(T_world_sensor, b.angle_rad),
                             config_.max_range_mm);
    if (hit) b.range_mm = hit->distance_mm;
  }
  return out;
}

PolarScan LmsScanner::scan(const Scene& scene, const Iso3& T_world_sensor) {
  PolarScan out;
  out.beams.resize(static_cast<size_t>(config_.beam_count));
  const Vec3 origin = T_world_sensor.translation();
  std::normal_distribution<double> noise(0.0, 1.0);
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  const int k = config_.footprint_samples;
  for (int i = 0; i < config_.beam_count; ++i) {
    Beam& b = out.beams[static_cast<size_t>(i)];
    b.angle_rad = deg2rad(config_.start_angle_deg + i * config_.step_deg);
    // The footprint: k sub-rays spread evenly over the divergence; the returned range is the
    // mean over the sub-rays that hit, so a beam straddling a near and a far surface returns a
    // range between them (a mixed pixel).
    double sum = 0.0;
    int hits = 0;
    for (int s = 0; s < k; ++s) {
      const double off = config_.footprint_offset_rad(s);
      const auto hit =
          raycast(scene, origin, beam_direction_world(T_world_sensor, b.angle_rad + off),
                  config_.max_range_mm);
      if (hit) {
        sum += hit->distance_mm;
        ++hits;
      }
    }
    // Draw the random numbers unconditionally so that one beam's outcome never shifts the
    // noise sequence of the others.
    const double n = noise(rng_);
    const double u = uniform(rng_);
    if (hits == 0 || static_cast<double>(hits) < config_.min_return_fraction * k) continue;
    if (u < config_.dropout_probability) continue;
    double r = sum / hits + config_.bias_mm + config_.random_error_mm * n;
    if (config_.resolution_mm > 0.0)
      r = std::round(r / config_.resolution_mm) * config_.resolution_mm;
    if (r < config_.min_range_mm || r > config_.max_range_mm) continue;
    b.range_mm = r;
  }
  return out;
}

}  // namespace depal::sim
