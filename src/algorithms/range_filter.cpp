#include "depal/algorithms/range_filter.hpp"

#include <chrono>
#include <stdexcept>

namespace depal::algo {

namespace {

enum Removal : unsigned char { kKeep = 0, kMixed, kSpike, kIsolated };

struct Neighbourhood {
  const OrganizedCloud& cloud;
  double jump2;
  double slack;

  const Vec3* get(int r, int c) const {
    if (r < 0 || c < 0 || r >= cloud.height || c >= cloud.width) return nullptr;
    const Vec3& p = cloud.at(r, c);
    return OrganizedCloud::valid(p) ? &p : nullptr;
  }
  bool near(const Vec3& a, const Vec3& b) const { return (a - b).squaredNorm() <= jump2; }

  // Mixed along one direction (dr, dc): p sits between a and b, far from both, while each side
  // is locally smooth (a2 near a, b2 near b). The smoothness test keeps steep, sparsely sampled
  // surfaces, whose pixels are evenly spaced and also "between" their neighbours.
  bool mixed(int r, int c, int dr, int dc, const Vec3& p) const {
    const Vec3* a = get(r - dr, c - dc);
    const Vec3* b = get(r + dr, c + dc);
    const Vec3* a2 = get(r - 2 * dr, c - 2 * dc);
    const Vec3* b2 = get(r + 2 * dr, c + 2 * dc);
    if (!a || !b || !a2 || !b2) return false;
    if (near(p, *a) || near(p, *b) || !near(*a, *a2) || !near(*b, *b2)) return false;
    return (p - *a).norm() + (p - *b).norm() <= slack * (*a - *b).norm();
  }
};

}  // namespace

RangeFilterResult filter_range_image(const OrganizedCloud& cloud, const RangeFilterConfig& config) {
  const auto t0 = std::chrono::steady_clock::now();
  if (cloud.width < 0 || cloud.height < 0 ||
      cloud.points_mm.size() !=
          static_cast<size_t>(cloud.width) * static_cast<size_t>(cloud.height))
    throw std::invalid_argument("range filter: cloud size does not match width x height");
  if (!(config.jump_mm > 0.0) || !(config.between_slack >= 1.0))
    throw std::invalid_argument("range filter: need jump_mm > 0 and between_slack >= 1");
  RangeFilterResult out;
  out.cloud = cloud;
  const Neighbourhood nb{cloud, config.jump_mm * config.jump_mm, config.between_slack};
  const Vec3 nan = Vec3::Constant(std::numeric_limits<double>::quiet_NaN());
  for (int r = 0; r < cloud.height; ++r) {
    for (int c = 0; c < cloud.width; ++c) {
      const Vec3& p = cloud.at(r, c);
      if (!OrganizedCloud::valid(p)) continue;
      ++out.valid_in;
      Removal why = kKeep;
      const Vec3* n4[4] = {nb.get(r, c - 1), nb.get(r, c + 1), nb.get(r - 1, c), nb.get(r + 1, c)};
      int valid = 0, consistent = 0, below = 0;
      for (const Vec3* q : n4) {
        if (!q) continue;
        ++valid;
        consistent += nb.near(p, *q) ? 1 : 0;
        below += q->z() < p.z() ? 1 : 0;
      }
      if (valid == 0) {
        if (config.remove_isolated) why = kIsolated;
      } else if (nb.mixed(r, c, 0, 1, p) || nb.mixed(r, c, 1, 0, p)) {
        why = kMixed;
      } else if (consistent == 0 && below == valid && config.remove_spikes) {
        why = kSpike;
      }
      switch (why) {
        case kKeep:
          ++out.valid_out;
          continue;
        case kMixed:
          ++out.mixed_removed;
          break;
        case kSpike:
          ++out.spikes_removed;
          break;
        case kIsolated:
          ++out.isolated_removed;
          break;
      }
      out.cloud.at(r, c) = nan;
    }
  }
  out.time_us =
      std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t0).count();
  return out;
}

}  // namespace depal::algo
