#include "depal/algorithms/range_filter.hpp"

#include <chrono>
#include <limits>
#include <stdexcept>
#include <type_traits>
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

enum class Verdict { kInvalid, kKept, kMixed, kSpike, kIsolated };

// Counts and removals of one band of rows.
struct Band {
  int valid_in = 0, valid_out = 0, mixed = 0, spikes = 0, isolated = 0;
  std::vector<int> removed;  // pixel indices (only when the output is applied afterwards)

  // Counts verdict v; true when it removes the pixel.
  bool count(Verdict v) {
    if (v == Verdict::kInvalid) return false;
    ++valid_in;
    switch (v) {
      case Verdict::kMixed:
        return ++mixed, true;
      case Verdict::kSpike:
        return ++spikes, true;
      case Verdict::kIsolated:
        return ++isolated, true;
      default:
        return ++valid_out, false;
    }
  }
};

void check(const OrganizedCloud& cloud, const RangeFilterConfig& config) {
  if (cloud.width < 0 || cloud.height < 0 ||
      cloud.points_mm.size() !=
          static_cast<size_t>(cloud.width) * static_cast<size_t>(cloud.height))
    throw std::invalid_argument("range filter: cloud size does not match width x height");
  if (!(config.jump_mm > 0.0) || !(config.between_slack >= 1.0))
    throw std::invalid_argument("range filter: need jump_mm > 0 and between_slack >= 1");
}

// Filters the w x h points `pts`. Every test reads `pts` unchanged, so the rows' two halves are
// filtered on two threads, each with its own band. With `dst` (a separate w x h buffer) each
// pixel's output is written there as it is decided (NaN when removed); without, each band lists
// its removals for the caller to apply afterwards.
void filter_rows(const Vec3* pts, int w, int h, const RangeFilterConfig& config, Vec3* dst,
                 Band (&bands)[2]) {
  const Tests tests{config.jump_mm * config.jump_mm, config.between_slack};
  const Vec3 nan = Vec3::Constant(std::numeric_limits<double>::quiet_NaN());
  const auto filter_band = [&](int r0, int r1, int band) {
    // What the tests read, in locals of this thread (a store of a count could alias values read
    // through references, which would then be reloaded for every pixel).
    const Tests t = tests;
    const int width = w, height = h;
    const Vec3* const points = pts;
    const bool remove_isolated = config.remove_isolated, remove_spikes = config.remove_spikes;
    // The valid point at (r, c), nullptr outside the image or for an invalid pixel.
    // `inside` (std::true_type): (r, c) is known to be in the image.
    const auto get = [=](int r, int c, auto inside) -> const Vec3* {
      if constexpr (!decltype(inside)::value)
        if (r < 0 || c < 0 || r >= height || c >= width) return nullptr;
      const Vec3* q = points + static_cast<ptrdiff_t>(r) * width + c;
      return OrganizedCloud::valid(*q) ? q : nullptr;
    };
    // `inside`: std::true_type when every pixel within 2 of (r, c) is in the image.
    const auto verdict = [=](int r, int c, const Vec3& p, auto inside) {
      if (!OrganizedCloud::valid(p)) return Verdict::kInvalid;
      const Vec3 *left = get(r, c - 1, inside), *right = get(r, c + 1, inside);
      const bool near_l = left && t.near(p, *left), near_r = right && t.near(p, *right);
      // Near a neighbour along the row and one along the column: neither mixed (that
      // needs both neighbours of a direction far) nor a spike (all far).
      const Vec3 *up = get(r - 1, c, inside), *down = get(r + 1, c, inside);
      const bool near_u = up && t.near(p, *up);
      if ((near_l || near_r) && near_u) return Verdict::kKept;
      const bool near_d = down && t.near(p, *down);
      if (!left && !right && !up && !down)
        return remove_isolated ? Verdict::kIsolated : Verdict::kKept;
      if ((left && right && !near_l && !near_r &&
           t.mixed(p, *left, *right, get(r, c - 2, inside), get(r, c + 2, inside))) ||
          (up && down && !near_u && !near_d &&
           t.mixed(p, *up, *down, get(r - 2, c, inside), get(r + 2, c, inside))))
        return Verdict::kMixed;
      // Far from and above every valid 4-neighbour.
      if (remove_spikes && !near_l && !near_r && !near_u && !near_d &&
          (!left || left->z() < p.z()) && (!right || right->z() < p.z()) &&
          (!up || up->z() < p.z()) && (!down || down->z() < p.z()))
        return Verdict::kSpike;
      return Verdict::kKept;
    };
    Band counts;
    for (int r = r0; r < r1; ++r) {
      const Vec3* const row = points + static_cast<ptrdiff_t>(r) * width;
      const Vec3* const above = r > 0 ? row - width : nullptr;
      const bool inner_row = r >= 2 && r + 2 < height;
      for (int c = 0; c < width; ++c) {
        const Vec3& p = row[c];
        // Inside the image, a valid pixel near the one above and one along its row is
        // kept by verdict's first test. That test without its validity checks (an
        // invalid neighbour is NaN or infinite: never near): most pixels end here.
        const bool kept_fast = above && c > 0 && c + 1 < width && OrganizedCloud::valid(p) &&
                               t.near(p, above[c]) &&
                               (t.near(p, row[c - 1]) || t.near(p, row[c + 1]));
        bool removed = false;
        if (kept_fast)
          ++counts.valid_in, ++counts.valid_out;
        else if (inner_row && c >= 2 && c + 2 < width)
          removed = counts.count(verdict(r, c, p, std::true_type{}));
        else
          removed = counts.count(verdict(r, c, p, std::false_type{}));
        const int i = r * width + c;
        if (dst)
          dst[i] = removed ? nan : p;
        else if (removed)
          counts.removed.push_back(i);
      }
    }
    bands[band] = std::move(counts);
  };
  split_rows(h, split_worthwhile(config.parallel, static_cast<long>(w) * h), filter_band);
}

// The bands' counts into `out`, and the time since t0.
void finish(RangeFilterResult& out, const Band (&bands)[2],
            std::chrono::steady_clock::time_point t0) {
  for (const Band& b : bands) {
    out.valid_in += b.valid_in;
    out.valid_out += b.valid_out;
    out.mixed_removed += b.mixed;
    out.spikes_removed += b.spikes;
    out.isolated_removed += b.isolated;
  }
  out.time_us =
      std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace

RangeFilterResult filter_range_image(const OrganizedCloud& cloud, const RangeFilterConfig& config) {
  const auto t0 = std::chrono::steady_clock::now();
  check(cloud, config);
  RangeFilterResult out;
  out.cloud.width = cloud.width;
  out.cloud.height = cloud.height;
  out.cloud.label = cloud.label;
  // Every element is written by the filter (no initial copy of the image).
  out.cloud.points_mm.resize(cloud.points_mm.size());
  Band bands[2];
  filter_rows(cloud.points_mm.data(), cloud.width, cloud.height, config, out.cloud.points_mm.data(),
              bands);
  finish(out, bands, t0);
  return out;
}

RangeFilterResult filter_range_image(OrganizedCloud&& cloud, const RangeFilterConfig& config) {
  const auto t0 = std::chrono::steady_clock::now();
  check(cloud, config);
  RangeFilterResult out;
  Band bands[2];
  filter_rows(cloud.points_mm.data(), cloud.width, cloud.height, config, nullptr, bands);
  const Vec3 nan = Vec3::Constant(std::numeric_limits<double>::quiet_NaN());
  for (const Band& b : bands)
    for (int i : b.removed) cloud.points_mm[static_cast<size_t>(i)] = nan;
  out.cloud = std::move(cloud);
  finish(out, bands, t0);
  return out;
}

}  // namespace depal::algo
