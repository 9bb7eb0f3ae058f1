#include "depal/sim/layer_eval.hpp"

#include <algorithm>
#include <cmath>

namespace depal::sim {

namespace {

ErrorStat stat(const std::vector<double>& v) {
  ErrorStat s;
  s.count = static_cast<int>(v.size());
  if (v.empty()) return s;
  double sum = 0.0, sq = 0.0;
  for (double x : v) sum += x;
  s.mean = sum / v.size();
  for (double x : v) sq += (x - s.mean) * (x - s.mean);
  s.stddev = v.size() > 1 ? std::sqrt(sq / (v.size() - 1)) : 0.0;
  return s;
}

/// Mean side direction error under the better of the two side pairings.
double orientation_error(const TruthCorner& t, const algo::Corner& d) {
  const double straight =
      angle_distance(t.side_rad[0], d.side_rad[0]) + angle_distance(t.side_rad[1], d.side_rad[1]);
  const double crossed =
      angle_distance(t.side_rad[0], d.side_rad[1]) + angle_distance(t.side_rad[1], d.side_rad[0]);
  return 0.5 * std::min(straight, crossed);
}

/// Largest incidence (rad) of the two sides: the angle between a side's normal and the beam
/// from the sensor (origin) to the middle of its seen part.
double max_incidence(const TruthCorner& t) {
  double worst = 0.0;
  for (size_t s = 0; s < 2; ++s) {
    const Vec2 d(std::cos(t.side_rad[s]), std::sin(t.side_rad[s]));
    const Vec2 mid = t.position_sensor + 0.5 * t.seen_mm[s] * d;
    const double sin_inc = std::abs(d.dot(mid.normalized()));  // beam . side = sin(incidence)
    worst = std::max(worst, std::asin(std::min(1.0, sin_inc)));
  }
  return worst;
}

}  // namespace

void CornerEvaluator::add(const std::vector<TruthCorner>& truth,
                          const std::vector<algo::Corner>& detected) {
  ++counts_.scans;
  counts_.detected += static_cast<int>(detected.size());
  const double lo = config_.min_seen_mm - config_.boundary_band_mm;
  const double hi = config_.min_seen_mm + config_.boundary_band_mm;
  const auto required = [&](const TruthCorner& t) {
    return t.min_seen_mm() >= hi && t.min_beams() >= config_.min_beams &&
           max_incidence(t) <= deg2rad(config_.max_incidence_deg);
  };
  for (const auto& t : truth) {
    if (required(t)) ++counts_.truth_corners;
    else if (t.min_seen_mm() >= lo) ++counts_.dont_care;
  }
  // Greedy one-to-one matching, closest pairs first.
  std::vector<std::pair<double, std::pair<size_t, size_t>>> pairs;
  for (size_t i = 0; i < detected.size(); ++i)
    for (size_t j = 0; j < truth.size(); ++j) {
      const double d = (detected[i].position - truth[j].position_sensor).norm();
      if (d <= config_.match_distance_mm) pairs.push_back({d, {i, j}});
    }
  std::sort(pairs.begin(), pairs.end());
  std::vector<bool> det_used(detected.size(), false), truth_used(truth.size(), false);
  for (const auto& [d, ij] : pairs) {
    const auto [i, j] = ij;
    if (det_used[i] || truth_used[j]) continue;
    det_used[i] = truth_used[j] = true;
    const TruthCorner& t = truth[j];
    if (t.min_seen_mm() < lo) {
      ++counts_.false_corners;  // a real corner, but not one with both sides seen long enough
      continue;
    }
    if (!required(t)) {
      ++counts_.ignored;
      continue;
    }
    ++counts_.matched;
    const algo::Corner& c = detected[i];
    magnitude_.push_back(std::abs(rad2deg(c.magnitude_rad) - 90.0));
    orientation_.push_back(rad2deg(orientation_error(t, c)));
    x_.push_back(std::abs(c.position.x() - t.position_sensor.x()));
    y_.push_back(std::abs(c.position.y() - t.position_sensor.y()));
    distance_.push_back(d);
    counts_.max_distance_mm = std::max(counts_.max_distance_mm, d);
  }
  for (bool used : det_used)
    if (!used) ++counts_.false_corners;
}

CornerEvalResult CornerEvaluator::result() const {
  CornerEvalResult r = counts_;
  r.magnitude_deg = stat(magnitude_);
  r.orientation_deg = stat(orientation_);
  r.x_mm = stat(x_);
  r.y_mm = stat(y_);
  r.distance_mm = stat(distance_);
  return r;
}

}  // namespace depal::sim
