#include "depal/algorithms/robust_line.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>

namespace depal::algo {

namespace {

// Deterministic 64-bit generator (splitmix64): the fit must not depend on global state.
struct SplitMix {
  std::uint64_t s;
  std::uint64_t next() {
    std::uint64_t z = (s += 0x9e3779b97f4a7c15ULL);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    return z ^ (z >> 31);
  }
};

// Chained 1D accumulators over the three components of `samples`: component k is accumulated
// only over the samples inside the peak windows of components 0..k-1. Returns the mean of the
// samples inside all three windows (nullopt if none).
std::optional<Vec3> chained_peak(const std::vector<Vec3>& samples, double bin,
                                 std::vector<int>& keep, std::vector<int>& hist) {
  keep.resize(samples.size());
  for (size_t i = 0; i < samples.size(); ++i) keep[i] = static_cast<int>(i);
  for (int k = 0; k < 3 && !keep.empty(); ++k) {
    double lo = samples[static_cast<size_t>(keep[0])][k], hi = lo;
    for (int i : keep) {
      lo = std::min(lo, samples[static_cast<size_t>(i)][k]);
      hi = std::max(hi, samples[static_cast<size_t>(i)][k]);
    }
    // Coarsen the bins when the spread is huge so the accumulator stays small.
    const double width = std::max(bin, (hi - lo) / 2048.0);
    const int bins = static_cast<int>((hi - lo) / width) + 1;
    hist.assign(static_cast<size_t>(bins), 0);
    for (int i : keep)
      ++hist[static_cast<size_t>((samples[static_cast<size_t>(i)][k] - lo) / width)];
    // Peak of the 3-bin moving sum (a sample near a bin border still counts for its peak).
    int best = 0, best_sum = -1;
    for (int b = 0; b < bins; ++b) {
      const int sum = hist[static_cast<size_t>(b)] +
                      (b > 0 ? hist[static_cast<size_t>(b - 1)] : 0) +
                      (b + 1 < bins ? hist[static_cast<size_t>(b + 1)] : 0);
      if (sum > best_sum) best_sum = sum, best = b;
    }
    const double centre = lo + (best + 0.5) * width;
    std::erase_if(keep, [&](int i) {
      return std::abs(samples[static_cast<size_t>(i)][k] - centre) > 1.5 * width;
    });
  }
  if (keep.empty()) return std::nullopt;
  Vec3 mean = Vec3::Zero();
  for (int i : keep) mean += samples[static_cast<size_t>(i)];
  return mean / static_cast<double>(keep.size());
}

// Indices of the points within tol of the line. The squared distance settles all but the points
// within rounding of the tolerance, which get the exact test (Line3::distance) as before.
void collect_inliers(std::span<const Vec3> points, const Line3& line, double tol,
                     std::vector<int>& out) {
  out.clear();
  const double t2 = tol * tol, lo = t2 * (1.0 - 1e-9), hi = t2 * (1.0 + 1e-9);
  const Vec3 q = line.point, d = line.direction;
  for (size_t i = 0; i < points.size(); ++i) {
    const Vec3& p = points[i];
    const double x = p.x() - q.x(), y = p.y() - q.y(), z = p.z() - q.z();
    const double cx = y * d.z() - z * d.y(), cy = z * d.x() - x * d.z(), cz = x * d.y() - y * d.x();
    const double sq = cx * cx + cy * cy + cz * cz;
    if (sq <= lo || (sq < hi && line.distance(p) <= tol)) out.push_back(static_cast<int>(i));
  }
}

}  // namespace

std::optional<RobustLineFit> robust_fit_line3(std::span<const Vec3> points,
                                              const RobustLineConfig& config) {
  RobustLineWorkspace ws;
  return robust_fit_line3(points, config, ws);
}

std::optional<RobustLineFit> robust_fit_line3(std::span<const Vec3> points,
                                              const RobustLineConfig& config,
                                              RobustLineWorkspace& ws) {
  const size_t n = points.size();
  if (n < 2) return std::nullopt;
  const auto ls = fit_line3(points);
  if (!ls) return std::nullopt;
  const Vec3 reference = ls->direction;
  // Stage 1: directions of point pairs, oriented consistently with the least-squares direction.
  std::vector<Vec3>& samples = ws.samples;
  samples.clear();
  SplitMix rng{0x5eed0000ULL + n};
  const double min_d2 = config.min_pair_distance_mm * config.min_pair_distance_mm;
  const double max_d2 = config.max_pair_distance_mm > 0.0
                            ? config.max_pair_distance_mm * config.max_pair_distance_mm
                            : std::numeric_limits<double>::infinity();
  const int attempts = (config.max_pair_distance_mm > 0.0 ? 16 : 4) * config.max_pairs;
  for (int attempt = 0; attempt < attempts && static_cast<int>(samples.size()) < config.max_pairs;
       ++attempt) {
    const Vec3 d = points[rng.next() % n] - points[rng.next() % n];
    const double d2 = d.squaredNorm();
    if (d2 < min_d2 || d2 > max_d2) continue;
    const Vec3 u = d / std::sqrt(d2);
    samples.push_back(u.dot(reference) < 0.0 ? Vec3(-u) : u);
  }
  if (samples.empty()) return std::nullopt;
  const auto dir = chained_peak(samples, 2.0 / config.direction_bins, ws.keep, ws.hist);
  if (!dir || dir->norm() < 1e-9) return std::nullopt;
  RobustLineFit fit;
  fit.pairs = static_cast<int>(samples.size());
  fit.accumulated.direction = dir->normalized();
  // Stage 2: offsets of the points from the line through the origin along d.
  samples.resize(n);
  const Vec3& d = fit.accumulated.direction;
  for (size_t i = 0; i < n; ++i) samples[i] = points[i] - points[i].dot(d) * d;
  const auto pos = chained_peak(samples, config.position_bin_mm, ws.keep, ws.hist);
  if (!pos) return std::nullopt;
  fit.accumulated.point = *pos;
  // Least-squares polish on the inliers, then the inliers of the polished line.
  collect_inliers(points, fit.accumulated, config.inlier_mm, fit.inliers);
  if (fit.inliers.size() < 2) return std::nullopt;
  std::vector<Vec3>& in = ws.inlier_points;
  in.clear();
  for (int i : fit.inliers) in.push_back(points[static_cast<size_t>(i)]);
  const auto refit = fit_line3(in);
  fit.line = refit ? *refit : fit.accumulated;
  if (fit.line.direction.dot(d) < 0.0) fit.line.direction = -fit.line.direction;
  collect_inliers(points, fit.line, config.inlier_mm, fit.inliers);
  if (fit.inliers.size() < 2) return std::nullopt;
  return fit;
}

}  // namespace depal::algo
