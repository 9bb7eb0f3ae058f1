#include "depal/algorithms/range_filter.hpp"

#include <chrono>
#include <cstdint>
#include <future>
#include <limits>
#include <stdexcept>
#include <utility>
#include <vector>

namespace depal::algo {

namespace {

constexpr std::uint8_t kValid = 1, kNearRight = 2, kNearDown = 4;  // per-pixel bits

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
  // Per pixel, computed once: bit kValid, and whether it is near its right / lower neighbour
  // (each pair's distance once, not once from either side).
  std::vector<std::uint8_t> bits(cloud.points_mm.size(), 0);
  const auto mark_rows = [&](int r0, int r1) {
    for (int r = r0; r < r1; ++r)
      for (int c = 0; c < w; ++c) {
        const ptrdiff_t i = static_cast<ptrdiff_t>(r) * w + c;
        if (!OrganizedCloud::valid(pts[i])) continue;
        std::uint8_t b = kValid;
        if (c + 1 < w && OrganizedCloud::valid(pts[i + 1]) && t.near(pts[i], pts[i + 1]))
          b |= kNearRight;
        if (r + 1 < h && OrganizedCloud::valid(pts[i + w]) && t.near(pts[i], pts[i + w]))
          b |= kNearDown;
        bits[static_cast<size_t>(i)] = b;
      }
  };
  // The valid point at (r, c), nullptr outside the image or for an invalid pixel.
  const auto get = [&](int r, int c) -> const Vec3* {
    if (r < 0 || c < 0 || r >= h || c >= w) return nullptr;
    const ptrdiff_t i = static_cast<ptrdiff_t>(r) * w + c;
    return (bits[static_cast<size_t>(i)] & kValid) ? pts + i : nullptr;
  };
  const auto bit = [&](const Vec3* q, std::uint8_t b) {
    return (bits[static_cast<size_t>(q - pts)] & b) != 0;
  };
  // Every test reads the unfiltered input; the removals are applied at the end.
  const auto test_rows = [&](int r0, int r1, RangeFilterResult& counts,
                             std::vector<int>& removed_rows) {
    for (int r = r0; r < r1; ++r) {
      for (int c = 0; c < w; ++c) {
        const Vec3& p = pts[static_cast<ptrdiff_t>(r) * w + c];
        if (!(bits[static_cast<size_t>(&p - pts)] & kValid)) continue;
        ++counts.valid_in;
        const Vec3 *left = get(r, c - 1), *right = get(r, c + 1), *up = get(r - 1, c),
                   *down = get(r + 1, c);
        const bool near_l = left && bit(left, kNearRight), near_r = right && bit(&p, kNearRight),
                   near_u = up && bit(up, kNearDown), near_d = down && bit(&p, kNearDown);
        const int valid = (left ? 1 : 0) + (right ? 1 : 0) + (up ? 1 : 0) + (down ? 1 : 0);
        if (valid == 0) {
          if (!config.remove_isolated) {
            ++counts.valid_out;
            continue;
          }
          ++counts.isolated_removed;
        } else if ((left && right && !near_l && !near_r &&
                    t.mixed(p, *left, *right, get(r, c - 2), get(r, c + 2))) ||
                   (up && down && !near_u && !near_d &&
                    t.mixed(p, *up, *down, get(r - 2, c), get(r + 2, c)))) {
          ++counts.mixed_removed;
        } else if (config.remove_spikes && !near_l && !near_r && !near_u && !near_d &&
                   (!left || left->z() < p.z()) && (!right || right->z() < p.z()) &&
                   (!up || up->z() < p.z()) && (!down || down->z() < p.z())) {
          // Far from and above every valid 4-neighbour.
          ++counts.spikes_removed;
        } else {
          ++counts.valid_out;
          continue;
        }
        removed_rows.push_back(r * w + c);
      }
    }
  };
  // Each pass on two threads, each half of the rows (the results are merged in row order).
  const int mid = config.parallel ? h / 2 : h;
  RangeFilterResult lower;
  std::vector<int> removed, removed_lower;
  const auto halves = [&](const auto& upper_half, const auto& lower_half) {
    std::future<void> done;
    if (mid < h) done = std::async(std::launch::async, lower_half);
    upper_half();
    if (mid < h) done.get();
  };
  halves([&] { mark_rows(0, mid); }, [&] { mark_rows(mid, h); });
  halves([&] { test_rows(0, mid, out, removed); },
         [&] { test_rows(mid, h, lower, removed_lower); });
  out.valid_in += lower.valid_in;
  out.valid_out += lower.valid_out;
  out.mixed_removed += lower.mixed_removed;
  out.spikes_removed += lower.spikes_removed;
  out.isolated_removed += lower.isolated_removed;
  removed.insert(removed.end(), removed_lower.begin(), removed_lower.end());
  const Vec3 nan = Vec3::Constant(std::numeric_limits<double>::quiet_NaN());
  for (int i : removed) cloud.points_mm[static_cast<size_t>(i)] = nan;
  out.cloud = std::move(cloud);
  out.time_us =
      std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t0).count();
  return out;
}

}  // namespace depal::algo
