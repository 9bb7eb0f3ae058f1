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

}  // namespace

TruthClass CornerEvaluator::classify(const TruthCorner& t) const {
  const double lo = config_.min_seen_mm - config_.boundary_band_mm;
  const double hi = config_.min_seen_mm + config_.boundary_band_mm;
  if (std::min(t.visible_mm[0], t.visible_mm[1]) < lo) return TruthClass::kShortSide;
  if (t.min_beams() < config_.min_beams) return TruthClass::kFewBeams;
  if (t.min_seen_mm() < lo) return TruthClass::kShortSide;
  if (t.min_seen_mm() < hi) return TruthClass::kBoundaryBand;
  return TruthClass::kCounted;
}

void CornerEvaluator::add(const std::vector<TruthCorner>& truth,
                          const std::vector<algo::Corner>& detected) {
  ++counts_.scans;
  counts_.detected += static_cast<int>(detected.size());
  std::vector<TruthClass> cls;
  cls.reserve(truth.size());
  for (const auto& t : truth) {
    cls.push_back(classify(t));
    switch (cls.back()) {
      case TruthClass::kShortSide:
        ++counts_.short_side;
        break;
      case TruthClass::kFewBeams:
        ++counts_.few_beams;
        break;
      case TruthClass::kBoundaryBand:
        ++counts_.boundary_band;
        break;
      case TruthClass::kCounted:
        ++counts_.truth_corners;
        break;
    }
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
    switch (cls[j]) {
      case TruthClass::kShortSide:  // a real corner, but not one with both sides seen
        ++counts_.false_corners;
        ++counts_.false_short_side;
        continue;
      case TruthClass::kFewBeams:
        ++counts_.ignored_few_beams;
        continue;
      case TruthClass::kBoundaryBand:
        ++counts_.ignored_boundary_band;
        continue;
      case TruthClass::kCounted:
        break;
    }
    const TruthCorner& t = truth[j];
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
