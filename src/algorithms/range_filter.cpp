#include "depal/algorithms/range_filter.hpp"

#include <chrono>
#include <limits>
#include <stdexcept>
#include <utility>
#include <vector>

#include "depal/algorithms/split_rows.hpp"

namespace depal::algo {

namespace {

struct Tests {
  double jump2;
  double slack;

  bool near(const Vec3& a, const Vec3& b) const { return (a - b).squaredNorm() <= jump2; }

  // Mixed along one direction: p sits between its neighbours a and b (both valid and far from p,
  // checked by the caller), while each side is locally smooth (a2 near a, b2 near b). The
  // smoothness test keeps steep, sparsely sampled surfaces, whose pixels are evenly spaced and
  // also "between" their neighbours.
  bool mixed(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3* a2, const Vec3* b2) const {
    if (!a2 || !b2 || !near(a, *a2) || !near(b, *b2)) return false;
    return (p - a).norm() + (p - b).norm() <= slack * (a - b).norm();
  }
};

}  // namespace

RangeFilterResult filter_range_image(const OrganizedCloud& cloud, const RangeFilterConfig& config) {
  return filter_range_image(OrganizedCloud(cloud), config);
}

RangeFilterResult filter_range_image(OrganizedCloud&& cloud, const RangeFilterConfig& config) {
  const auto t0 = std::chrono::steady_clock::now();
  if (cloud.width < 0 || cloud.height < 0 ||
      cloud.points_mm.size() !=
          static_cast<size_t>(cloud.width) * static_cast<size_t>(cloud.height))
    throw std::invalid_argument("range filter: cloud size does not match width x height");
  if (!(config.jump_mm > 0.0) || !(config.between_slack >= 1.0))
    throw std::invalid_argument("range filter: need jump_mm > 0 and between_slack >= 1");
  RangeFilterResult out;
  const Tests t{config.jump_mm * config.jump_mm, config.between_slack};
  const int w = cloud.width, h = cloud.height;
  const Vec3* const pts = cloud.points_mm.data();
  // The valid point at (r, c), nullptr outside the image or for an invalid pixel.
  const auto get = [&](int r, int c) -> const Vec3* {
    if (r < 0 || c < 0 || r >= h || c >= w) return nullptr;
    const Vec3* q = pts + static_cast<ptrdiff_t>(r) * w + c;
    return OrganizedCloud::valid(*q) ? q : nullptr;
  };
  // Every test reads the unfiltered input; the removals are applied at the end, so the rows'
  // two halves are filtered on two threads, each with its own counts and removals.
  struct Band {
    int valid_in = 0, valid_out = 0, mixed = 0, spikes = 0, isolated = 0;
    std::vector<int> removed;
  };
  Band bands[2];
  split_rows(
      h, split_worthwhile(config.parallel, static_cast<long>(w) * h),
      [&](int r0, int r1, int band) {
        Band& b = bands[band];
        for (int r = r0; r < r1; ++r) {
          for (int c = 0; c < w; ++c) {
            const Vec3& p = pts[static_cast<ptrdiff_t>(r) * w + c];
            if (!OrganizedCloud::valid(p)) continue;
            ++b.valid_in;
            const Vec3 *left = get(r, c - 1), *right = get(r, c + 1), *up = get(r - 1, c),
                       *down = get(r + 1, c);
            const bool near_l = left && t.near(p, *left), near_r = right && t.near(p, *right),
                       near_u = up && t.near(p, *up), near_d = down && t.near(p, *down);
            const int valid = (left ? 1 : 0) + (right ? 1 : 0) + (up ? 1 : 0) + (down ? 1 : 0);
            if (valid == 0) {
              if (!config.remove_isolated) {
                ++b.valid_out;
                continue;
              }
              ++b.isolated;
            } else if ((left && right && !near_l && !near_r &&
                        t.mixed(p, *left, *right, get(r, c - 2), get(r, c + 2))) ||
                       (up && down && !near_u && !near_d &&
                        t.mixed(p, *up, *down, get(r - 2, c), get(r + 2, c)))) {
              ++b.mixed;
            } else if (config.remove_spikes && !near_l && !near_r && !near_u && !near_d &&
                       (!left || left->z() < p.z()) && (!right || right->z() < p.z()) &&
                       (!up || up->z() < p.z()) && (!down || down->z() < p.z())) {
              // Far from and above every valid 4-neighbour.
              ++b.spikes;
            } else {
              ++b.valid_out;
              continue;
            }
            b.removed.push_back(r * w + c);
          }
        }
      });
  const Vec3 nan = Vec3::Constant(std::numeric_limits<double>::quiet_NaN());
  for (const Band& b : bands) {
    out.valid_in += b.valid_in;
    out.valid_out += b.valid_out;
    out.mixed_removed += b.mixed;
    out.spikes_removed += b.spikes;
    out.isolated_removed += b.isolated;
    for (int i : b.removed) cloud.points_mm[static_cast<size_t>(i)] = nan;
  }
  out.cloud = std::move(cloud);
  out.time_us =
      std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t0).count();
  return out;
}

}  // namespace depal::algo
