#include "depal/algorithms/scan_line.hpp"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <stdexcept>

namespace depal::algo {

namespace {

using Clock = std::chrono::steady_clock;

double micros(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double, std::micro>(b - a).count();
}

// Two doubles per instruction (SSE2, NEON) through the GCC / Clang vector extensions, for the
// branch-free per-point loops (two points per round); every lane does the same IEEE operations
// as the scalar code it replaces, so the results are bitwise those of the scalar code.
using D2 = double __attribute__((vector_size(16)));
using M2 = std::int64_t __attribute__((vector_size(16)));

D2 load2(const double* p) {
  D2 v;
  std::memcpy(&v, p, sizeof v);
  return v;
}

D2 abs2(D2 v) {
  const M2 sign = {INT64_MIN, INT64_MIN};
  return (D2)((M2)v & ~sign);
}

/// Unit depth direction at p (away from the sensor).
Vec2 depth_direction(const Vec2& p, DepthAxis axis) {
  if (axis == DepthAxis::kY) return Vec2::UnitY();
  const double r = p.norm();
  return r > 0.0 ? Vec2(p / r) : Vec2::UnitX();
}

/// The depths |p| of the kRange axis, two square roots per SIMD instruction.
void norms(std::span<const Vec2> p, std::vector<double>& out) {
  out.resize(p.size());
  size_t i = 0;
  for (; i + 1 < p.size(); i += 2) {
    const Eigen::Array2d r = Eigen::Array2d(p[i].squaredNorm(), p[i + 1].squaredNorm()).sqrt();
    out[i] = r(0);
    out[i + 1] = r(1);
  }
  if (i < p.size()) out[i] = p[i].norm();
}

/// RMS orthogonal residual of the least-squares line through three consecutive points a, b, c
/// (closed form: the smallest eigenvalue of their scatter matrix), without the trigonometry of a
/// full fit, for the triples (q_0, q_1, q_2) and (q_1, q_2, q_3), q_i = (x[i], y[i]), at once (one
/// per lane: the square roots go two per SIMD instruction; the lanes load straight from the
/// coordinate arrays, no shuffles). The scatter is taken about the middle point b (u = a - b,
/// v = c - b, centroid (u + v) / 3).
[[gnu::always_inline]] inline Eigen::Array2d rms3_pair(const double* x, const double* y) {
  using A = Eigen::Array2d;
  using Lanes = Eigen::Map<const A>;
  constexpr double kThird = 1.0 / 3.0;
  const A bx = Lanes(x + 1), by = Lanes(y + 1);
  const A ux = Lanes(x) - bx, uy = Lanes(y) - by, vx = Lanes(x + 2) - bx, vy = Lanes(y + 2) - by;
  const A sx = ux + vx, sy = uy + vy;
  const A sxx = ux * ux + vx * vx - kThird * sx * sx;
  const A syy = uy * uy + vy * vy - kThird * sy * sy;
  const A sxy = ux * uy + vx * vy - kThird * sx * sy;
  const A half_diff = 0.5 * (sxx - syy);
  const A lmin = 0.5 * (sxx + syy) - (half_diff * half_diff + sxy * sxy).sqrt();
  return (lmin.max(0.0) * kThird).sqrt();
}

/// Squared distance of p from the infinite line through a and b (|p - a|^2 when a == b);
/// squared to keep square roots out of the per-point loops.
double distance_to_chord_sq(const Vec2& p, const Vec2& a, const Vec2& b) {
  const Vec2 d = b - a;
  const double len2 = d.squaredNorm();
  const Vec2 ap = p - a;
  if (len2 < 1e-24) return ap.squaredNorm();
  const double cross = d.x() * ap.y() - d.y() * ap.x();
  return cross * cross / len2;
}

/// distance_to_chord_sq(q_1, q_0, q_2) and distance_to_chord_sq(q_2, q_1, q_3), q_i = (x[i],
/// y[i]), one per lane.
D2 distance_to_chord_sq_pair(const double* x, const double* y) {
  const D2 ax = load2(x), ay = load2(y), px = load2(x + 1), py = load2(y + 1);
  const D2 bx = load2(x + 2), by = load2(y + 2);
  const D2 dx = bx - ax, dy = by - ay;
  const D2 len2 = dx * dx + dy * dy;
  const D2 apx = px - ax, apy = py - ay;
  const D2 cross = dx * apy - dy * apx;
  const D2 tiny = {1e-24, 1e-24};
  // The division's lane of a degenerate chord (inf or NaN) is not chosen.
  return len2 < tiny ? apx * apx + apy * apy : cross * cross / len2;
}

/// The running sums of the quality stage (eq. 5 and the robust noise samples), in scan order.
struct QualitySums {
  double rms = 0.0;    ///< sum of the smooth windows' 3-point RMS
  int smooth = 0;      ///< smooth windows
  size_t samples = 0;  ///< noise samples written (robust)
};

/// Adds window j of a round (scan order): its RMS when smooth (adding 0 otherwise leaves the sum
/// exact, branch-free) and, robust, its chord distance as the next noise sample.
template <bool kRobust>
[[gnu::always_inline]] inline void add_window(QualitySums& s, double* scratch, double rms,
                                              double chord_sq, double step, double jump) {
  const bool smooth = !(step > jump);
  s.rms += smooth ? rms : 0.0;
  s.smooth += smooth;
  scratch[s.samples] = chord_sq;
  s.samples += kRobust && smooth;
}

#if defined(__x86_64__) && defined(__GNUC__)
using D4 = double __attribute__((vector_size(32)));
using M4 = std::int64_t __attribute__((vector_size(32)));

[[gnu::target("avx"), gnu::always_inline]] inline D4 load4(const double* p) {
  D4 v;
  std::memcpy(&v, p, sizeof v);
  return v;
}

[[gnu::target("avx"), gnu::always_inline]] inline D4 all(double v) {
  return D4{v, v, v, v};
}

/// The quality stage's windows four per round with 256-bit AVX where the CPU has it (checked at
/// run time; the build targets plain x86-64): lane j of a round is window k + j, with
/// rms3_pair's and distance_to_chord_sq_pair's operations in the same order (IEEE, no FMA), so
/// the results are bitwise those of the two-lane code; the sums then go in scan order. Half the
/// instructions of the two-lane loop, which (not the divider) bounded it. Windows k = 1, 5, 9,
/// ... while k + 4 < n; returns the first window left to the caller.
template <bool kRobust>
[[gnu::target("avx")]] size_t quality_windows_avx(const double* x, const double* y,
                                                  const double* depth, size_t n, double jump,
                                                  double* scratch, QualitySums& sums) {
  constexpr double kThird = 1.0 / 3.0;
  const M4 sign = {INT64_MIN, INT64_MIN, INT64_MIN, INT64_MIN};
  size_t k = 1;
  for (; k + 4 < n; k += 4) {
    const D4 ax = load4(x + k - 1), ay = load4(y + k - 1), bx = load4(x + k), by = load4(y + k);
    const D4 cx = load4(x + k + 1), cy = load4(y + k + 1);
    // rms3_pair
    const D4 ux = ax - bx, uy = ay - by, vx = cx - bx, vy = cy - by;
    const D4 sx = ux + vx, sy = uy + vy;
    const D4 sxx = ux * ux + vx * vx - all(kThird) * sx * sx;
    const D4 syy = uy * uy + vy * vy - all(kThird) * sy * sy;
    const D4 sxy = ux * uy + vx * vy - all(kThird) * sx * sy;
    const D4 half_diff = all(0.5) * (sxx - syy);
    const D4 lmin =
        all(0.5) * (sxx + syy) - __builtin_ia32_sqrtpd256(half_diff * half_diff + sxy * sxy);
    // Eigen's max(lmin, 0) is maxpd(0, lmin): lmin on ties and NaN.
    const D4 rms = __builtin_ia32_sqrtpd256(__builtin_ia32_maxpd256(all(0.0), lmin) * all(kThird));
    D4 chord_sq = all(0.0);
    if constexpr (kRobust) {  // distance_to_chord_sq_pair
      const D4 dx = cx - ax, dy = cy - ay;
      const D4 len2 = dx * dx + dy * dy;
      const D4 apx = bx - ax, apy = by - ay;
      const D4 cross = dx * apy - dy * apx;
      chord_sq = len2 < all(1e-24) ? apx * apx + apy * apy : cross * cross / len2;
    }
    const D4 step = (D4)((M4)(load4(depth + k + 1) - load4(depth + k - 1)) & ~sign);
    for (int j = 0; j < 4; ++j)
      add_window<kRobust>(sums, scratch, rms[j], chord_sq[j], step[j], jump);
  }
  return k;
}

bool cpu_has_avx() {
  static const bool has = __builtin_cpu_supports("avx");
  return has;
}
#endif

/// The k-th smallest (0-based) of v by quickselect with branch-free partitions (reorders v):
/// the noise samples come in no useful order, so the branches of std::nth_element mispredict.
double kth_smallest(std::span<double> v, size_t k) {
  size_t lo = 0, hi = v.size();  // the answer is in v[lo, hi)
  while (hi - lo > 1) {
    const double x0 = v[lo], x1 = v[lo + (hi - lo) / 2], x2 = v[hi - 1];
    const double pivot = std::max(std::min(x0, x1), std::min(std::max(x0, x1), x2));
    // [lo, less) < pivot, then [less, equal) == pivot; the pivot is an element, so
    // equal > less and every round shrinks the range.
    size_t less = lo;
    for (size_t j = lo; j < hi; ++j) {
      const double t = v[j];
      v[j] = v[less];
      v[less] = t;
      less += t < pivot;
    }
    if (k < less) {
      hi = less;
      continue;
    }
    size_t equal = less;
    for (size_t j = less; j < hi; ++j) {
      const double t = v[j];
      v[j] = v[equal];
      v[equal] = t;
      equal += t <= pivot;
    }
    if (k < equal) return pivot;
    lo = equal;
  }
  return v[lo];
}

/// Sum of the `keep` smallest values of v (reorders v), in four partial sums (two per SIMD
/// instruction, branch-free): one running sum would wait for every addition's result.
double sum_of_smallest(std::span<double> v, size_t keep) {
  const double cut = kth_smallest(v, keep - 1);
  const D2 vcut = {cut, cut};
  D2 sum0 = {0.0, 0.0}, sum1 = sum0;
  M2 below0 = {0, 0}, below1 = below0;  // minus the counts (a true lane of a mask is -1)
  size_t i = 0;
  for (; i + 3 < v.size(); i += 4) {
    const D2 a = load2(&v[i]), b = load2(&v[i + 2]);
    const M2 in_a = a < vcut, in_b = b < vcut;
    sum0 += (D2)((M2)a & in_a);
    sum1 += (D2)((M2)b & in_b);
    below0 += in_a;
    below1 += in_b;
  }
  double sum = (sum0[0] + sum0[1]) + (sum1[0] + sum1[1]);
  auto below = static_cast<size_t>(-(below0[0] + below0[1] + below1[0] + below1[1]));
  for (; i < v.size(); ++i) {
    const bool in = v[i] < cut;
    sum += in ? v[i] : 0.0;
    below += in;
  }
  return sum + static_cast<double>(keep - below) * cut;  // the ties at the cut
}

/// Orients the line's normal toward the sensor (against the depth direction at its centroid).
void orient_toward_sensor(Line2& line, DepthAxis axis) {
  if (line.normal.dot(depth_direction(line.point, axis)) > 0.0) {
    line.normal = -line.normal;
    line.direction = -line.direction;
    line.offset = -line.offset;
  }
}

class Segmenter {
 public:
  Segmenter(std::span<const Vec2> points, std::span<const double> ranges,
            const ScanLineConfig& config, ScanLineWorkspace& ws, ScanLineResult& out)
      : p_(points),
        depths_(ranges),
        cfg_(config),
        ws_(ws),
        out_(out),
        robust_(config.method == SegmentationMethod::kRobust) {}

  Clock::time_point run() {
    const bool timed = cfg_.stage_timings;
    const auto now = [timed] { return timed ? Clock::now() : Clock::time_point{}; };
    const auto t0 = now();
    prepare();
    if (robust_)
      quality<true>();
    else
      quality<false>();
    const auto t1 = now();
    split();
    const auto t2 = now();
    approximate();
    const auto t3 = now();
    merge();
    const auto t4 = now();
    edges();
    const auto t5 = now();
    out_.timing = {micros(t0, t1), micros(t1, t2), micros(t2, t3),
                   micros(t3, t4), micros(t4, t5), micros(t0, t5)};
    return t5;
  }

 private:
  int n() const { return static_cast<int>(p_.size()); }
  double jump_threshold() const { return 2.0 * (cfg_.resolution_mm + cfg_.random_error_mm); }

  void prepare() {
    out_.segments.clear();
    out_.edges.clear();
    out_.rho_mm = out_.t_split_mm = out_.noise_sigma_mm = 0.0;
    out_.smooth_points = out_.rejected_points = 0;
    ws_.usable.assign(p_.size(), 1);
    // The robust method's rejection stage sets the usable weight of every point; the weights
    // are set by each fit over its own range (trim_points).
    ws_.weights.resize(p_.size());
    if (robust_)
      ws_.usable_weight.resize(p_.size());
    else
      ws_.usable_weight.assign(p_.size(), 1.0);
    ws_.scratch.resize(p_.size());  // at most one noise sample per point
    ws_.x.resize(p_.size());
    ws_.y.resize(p_.size());
    for (size_t i = 0; i < p_.size(); ++i) {
      ws_.x[i] = p_[i].x();
      ws_.y[i] = p_[i].y();
    }
    // The depths of the 2 (R + E) test: the measured ranges when the caller has them.
    if (cfg_.depth == DepthAxis::kY) {
      depths_ = ws_.y;
    } else if (depths_.empty() && !p_.empty()) {
      norms(p_, ws_.depth);
      depths_ = ws_.depth;
    }
  }

  // Stage 1, eq. (5). The robust method also collects, per smooth point, its distance from the
  // chord of its neighbours: for i.i.d. orthogonal noise sigma that distance has standard
  // deviation sigma * sqrt(3/2). A median would collapse on 10 mm quantised ranges (many zero
  // differences), so sigma comes from the RMS of the smallest 90 % (outliers and corners cut
  // off), corrected for the truncation of a normal distribution at its 90 % quantile.
  template <bool kRobust>
  void quality() {
    const double jump = jump_threshold();
    QualitySums sums;
    // One pass, two windows (k - 1, k, k + 1) and (k, k + 1, k + 2) per round (four with AVX),
    // then a last single window.
    const size_t n = p_.size();
    const double* depth = depths_.data();
    const double *x = ws_.x.data(), *y = ws_.y.data();
    double* scratch = ws_.scratch.data();
    size_t k = 1;
#if defined(__x86_64__) && defined(__GNUC__)
    if (cfg_.use_avx && cpu_has_avx()) k = quality_windows_avx<kRobust>(x, y, depth, n, jump, scratch, sums);
#endif
    const auto add_pair = [&](const Eigen::Array2d& rms, D2 chord_sq, D2 step, int lanes) {
      for (int j = 0; j < lanes; ++j)
        add_window<kRobust>(sums, scratch, rms(j), chord_sq[j], step[j], jump);
    };
    for (; k + 2 < n; k += 2) {
      const D2 chord_sq = kRobust ? distance_to_chord_sq_pair(x + k - 1, y + k - 1) : D2{};
      add_pair(rms3_pair(x + k - 1, y + k - 1), chord_sq,
               abs2(load2(depth + k + 1) - load2(depth + k - 1)), 2);
    }
    if (k + 1 < n) {  // the last window, and a copy of its last point as the second lane's
      const double qx[4] = {x[k - 1], x[k], x[k + 1], x[k + 1]};
      const double qy[4] = {y[k - 1], y[k], y[k + 1], y[k + 1]};
      const D2 chord_sq = kRobust ? distance_to_chord_sq_pair(qx, qy) : D2{};
      const D2 step = {std::abs(depth[k + 1] - depth[k - 1]), 0.0};
      add_pair(rms3_pair(qx, qy), chord_sq, step, 1);
    }
    if constexpr (kRobust) reject_mixed_pixels();
    const std::span<double> noise(ws_.scratch.data(), sums.samples);
    out_.smooth_points = sums.smooth;
    out_.rho_mm = sums.smooth > 0 ? sums.rms / sums.smooth : 0.0;
    out_.t_split_mm = out_.rho_mm + cfg_.resolution_mm;
    if (!noise.empty()) {
      // The samples are squared distances: the 90 % cut and the RMS work on them directly.
      const auto keep = std::max<size_t>(1, noise.size() * 9 / 10);
      const double sq = sum_of_smallest(noise, keep);
      // Var of N(0, 1) truncated to +-1.645 is 0.6232.
      out_.noise_sigma_mm = std::sqrt(sq / static_cast<double>(keep) / (0.6232 * 1.5));
      out_.t_split_mm =
          std::max({out_.t_split_mm, cfg_.split_sigmas * out_.noise_sigma_mm,
                    cfg_.split_floor_errors * (cfg_.resolution_mm + cfg_.random_error_mm)});
    }
  }

  // A mixed pixel (a beam straddling a jump) or an isolated outlier lies far from the straight
  // continuation of both its left and its right neighbours; a point on any surface, even seen at a
  // grazing angle, lies on the continuation of at least one side.
  void reject_mixed_pixels() {
    const double jump2 = jump_threshold() * jump_threshold();
    // One pass that decides each point and compacts the usable ones branch-free: every point
    // is written at the next free slot, which only a usable point keeps.
    const size_t count = p_.size();
    ws_.kept.resize(count);
    ws_.kept_x.resize(count);
    ws_.kept_y.resize(count);
    const double *x = ws_.x.data(), *y = ws_.y.data();
    char* usable = ws_.usable.data();
    int* kept = ws_.kept.data();
    double *kept_x = ws_.kept_x.data(), *kept_y = ws_.kept_y.data();
    double* usable_weight = ws_.usable_weight.data();
    size_t m = 0;
    const auto keep = [&](size_t i, bool use) {
      kept[m] = static_cast<int>(i);
      kept_x[m] = x[i];
      kept_y[m] = y[i];
      usable_weight[i] = use ? 1.0 : 0.0;
      m += use;
    };
    const auto step_sq = [&](size_t i) {  // |p_i - p_i-1|^2
      const double dx = x[i] - x[i - 1], dy = y[i] - y[i - 1];
      return dx * dx + dy * dy;
    };
    // The first two and last two points lack the pair of neighbours on one side.
    const size_t lo = std::min<size_t>(2, count), hi = count >= 4 ? count - 2 : lo;
    size_t i = 0;
    for (; i < lo; ++i) keep(i, true);
    double left = i < hi ? step_sq(i) : 0.0;
    for (; i < hi; ++i) {
      const double right = step_sq(i + 1);
      bool use = true;
      // The distance from the left extrapolation is at most |p_i - p_i-1| (likewise right):
      // close neighbours, the common case, settle it without the chord distances.
      if ((left > jump2) & (right > jump2)) [[unlikely]] {
        use = !(distance_to_chord_sq(p_[i], p_[i - 2], p_[i - 1]) > jump2 &&
                distance_to_chord_sq(p_[i], p_[i + 1], p_[i + 2]) > jump2);
        usable[i] = use;
      }
      keep(i, use);
      left = right;
    }
    for (; i < count; ++i) keep(i, true);
    ws_.kept.resize(m);
    ws_.kept_x.resize(m);
    ws_.kept_y.resize(m);
    out_.rejected_points = n() - static_cast<int>(m);
  }

  double trim_distance() const {
    return std::max(cfg_.trim_sigmas * out_.noise_sigma_mm, cfg_.resolution_mm);
  }

  int kept_index(int pos) const {
    return robust_ ? ws_.kept[static_cast<size_t>(pos)] : pos;
  }

  /// Farthest point of q[a+1 .. b-1] (q = (x, y), coordinate arrays) from the chord q[a] q[b]
  /// when farther than t, else -1; the first of equally far points. |cross| is compared against
  /// t * |chord| to avoid a division per point; a degenerate chord (both ends on one spot)
  /// compares plain distances.
  static int farthest_beyond(const double* x, const double* y, int a, int b, double t) {
    const double ax = x[a], ay = y[a];
    const double cx = x[b] - ax, cy = y[b] - ay;
    const double len = Vec2(cx, cy).norm();
    int best = -1;
    if (len < 1e-12) {
      double best_d = t;
      for (int k = a + 1; k < b; ++k) {
        const double d = Vec2(x[k] - ax, y[k] - ay).norm();
        if (d > best_d) best_d = d, best = k;
      }
      return best;
    }
    const auto dist = [&](int k) { return std::abs(cx * (y[k] - ay) - cy * (x[k] - ax)); };
    const D2 vax = {ax, ax}, vay = {ay, ay}, vcx = {cx, cx}, vcy = {cy, cy};
    const auto dist2 = [&](int k) {  // dist(k), dist(k + 1)
      return abs2(vcx * (load2(y + k) - vay) - vcy * (load2(x + k) - vax));
    };
    const auto max2 = [](D2 u, D2 v) { return u > v ? u : v; };
    // Blocks of 8 points: their maximum branch-free, two per instruction; the block that holds
    // the farthest point is searched again for its first point at that distance.
    constexpr int kBlock = 8;
    double best_d = t * len;
    int best_block = -1;
    int k = a + 1;
    for (; k + kBlock <= b; k += kBlock) {
      const D2 m = max2(max2(dist2(k), dist2(k + 2)), max2(dist2(k + 4), dist2(k + 6)));
      const double block_d = std::max(m[0], m[1]);
      if (block_d > best_d) best_d = block_d, best_block = k;
    }
    for (; k < b; ++k) {
      const double d = dist(k);
      if (d > best_d) best_d = d, best = k;
    }
    if (best >= 0 || best_block < 0) return best;
    k = best_block;
    while (dist(k) != best_d) ++k;  // the same arithmetic as in dist2: an exact match
    return k;
  }

  // Stage 2: Duda-Hart iterative end-point fit, depth first so spans come out in scan order.
  // The paper splits AC / CE at the farthest point C (shared); the robust method gives C to the
  // left span only, so that no point is fitted twice.
  void split() {
    ws_.spans.clear();
    ws_.stack.clear();
    // The robust method splits the kept points, contiguous.
    const double* x = robust_ ? ws_.kept_x.data() : ws_.x.data();
    const double* y = robust_ ? ws_.kept_y.data() : ws_.y.data();
    const int m = robust_ ? static_cast<int>(ws_.kept.size()) : n();
    if (m == 0) return;
    ws_.stack.emplace_back(0, m - 1);
    const double t = out_.t_split_mm;
    while (!ws_.stack.empty()) {
      const auto [a, b] = ws_.stack.back();
      ws_.stack.pop_back();
      const int best = farthest_beyond(x, y, a, b, t);
      if (best < 0) {
        ws_.spans.emplace_back(a, b);
        continue;
      }
      const int right_start = robust_ ? best + 1 : best;
      ws_.stack.emplace_back(right_start, b);
      ws_.stack.emplace_back(a, best);
    }
  }

  /// The moments of the usable points of [first, end) about the first point (so that the
  /// centred scatter keeps precision): LineMoments::add two points per round, one per lane.
  LineMoments usable_moments(size_t first, size_t end) const {
    const double rx = ws_.x[first], ry = ws_.y[first];
    const D2 vrx = {rx, rx}, vry = {ry, ry};
    D2 w = {0, 0}, sx = w, sy = w, sxx = w, sxy = w, syy = w;
    size_t i = first;
    for (; i + 1 < end; i += 2) {
      const D2 u = load2(&ws_.usable_weight[i]);
      const D2 dx = load2(&ws_.x[i]) - vrx, dy = load2(&ws_.y[i]) - vry;
      const D2 udx = u * dx, udy = u * dy;
      w += u;
      sx += udx;
      sy += udy;
      sxx += udx * dx;
      sxy += udx * dy;
      syy += udy * dy;
    }
    LineMoments m{Vec2(rx, ry),    w[0] + w[1],     sx[0] + sx[1],  sy[0] + sy[1],
                  sxx[0] + sxx[1], sxy[0] + sxy[1], syy[0] + syy[1]};
    if (i < end) m.add(p_[i], ws_.usable_weight[i]);
    return m;
  }

  /// One trimming round of fit(): the usable points of [first, end) within the trim distance
  /// of `line` get weight 1, the others 0; `m` gains the points that re-entered and loses those
  /// that left (all usable points count as in before the first round), in scan order. Two
  /// points per round, branch-free unless one changed; false when none changed.
  bool trim_points(const Line2& line, size_t first, size_t end, bool first_round, LineMoments& m) {
    const double trim = trim_distance();
    const double* usable = ws_.usable_weight.data();
    double* weights = ws_.weights.data();
    bool changed = false;
    const auto update = [&](size_t i, double was, double now) {
      weights[i] = now;
      if (now == was) return;
      m.add(p_[i], now > was ? 1.0 : -1.0);
      changed = true;
    };
    // signed_distance's arithmetic, (n.x x + n.y y) - offset, lane by lane.
    const D2 nx = {line.normal.x(), line.normal.x()}, ny = {line.normal.y(), line.normal.y()};
    const D2 offset = {line.offset, line.offset}, limit = {trim, trim};
    size_t i = first;
    for (; i + 1 < end; i += 2) {
      const D2 u = load2(&usable[i]);
      const D2 now =
          (D2)((M2)u & (abs2(nx * load2(&ws_.x[i]) + ny * load2(&ws_.y[i]) - offset) <= limit));
      const D2 was = first_round ? u : load2(&weights[i]);
      if (now[0] == was[0] && now[1] == was[1]) {
        std::memcpy(&weights[i], &now, sizeof now);
        continue;
      }
      update(i, was[0], now[0]);
      update(i + 1, was[1], now[1]);
    }
    if (i < end) {
      const double was = first_round ? usable[i] : weights[i];
      update(i, was, usable[i] > 0.0 && std::abs(line.signed_distance(p_[i])) <= trim ? 1.0 : 0.0);
    }
    return changed;
  }

  // Least-squares fit of points [first, last] (robust: the usable ones); the robust method then
  // drops points beyond trim_sigmas * sigma (at least R) and refits, twice, updating the running
  // moments by the points that left or re-entered only. Returns false when the fit degenerates.
  bool fit(ScanLineSegment& s) {
    const auto first = static_cast<size_t>(s.first), end = static_cast<size_t>(s.last) + 1;
    LineMoments m = usable_moments(first, end);
    std::optional<Line2> line = m.line();
    s.support = static_cast<int>(m.w);
    if (robust_) {
      for (int iter = 0; iter < 2 && line; ++iter) {
        if (!trim_points(*line, first, end, iter == 0, m)) break;
        line = m.line();
        s.support = static_cast<int>(m.w);
      }
    }
    if (!line) return false;
    s.line = *line;
    orient_toward_sensor(s.line, cfg_.depth);
    int a = s.first, b = s.last;
    if (robust_) {
      while (a < b && ws_.weights[static_cast<size_t>(a)] <= 0.0) ++a;
      while (b > a && ws_.weights[static_cast<size_t>(b)] <= 0.0) --b;
      // Trimmed end points are released, so that the neighbour can claim them.
      s.first = a;
      s.last = b;
    }
    const auto project = [&](const Vec2& q) -> Vec2 {
      return q - s.line.signed_distance(q) * s.line.normal;
    };
    s.start = project(p_[a]);
    s.end = project(p_[b]);
    return true;
  }

  bool too_small(const ScanLineSegment& s) const {
    return s.support < cfg_.min_support || s.length_mm() < cfg_.min_length_mm;
  }

  // Stage 3: refit every split span by least squares. The robust method drops thinly supported
  // fragments (the split leaves them around corners and mixed pixels) and lets the neighbouring
  // segments grow over the freed points that fit them better than the other neighbour.
  void approximate() {
    for (const auto& [a, b] : ws_.spans) {
      ScanLineSegment s;
      s.first = kept_index(a);
      s.last = kept_index(b);
      if (s.last <= s.first || !fit(s) || (robust_ && too_small(s))) continue;
      out_.segments.push_back(s);
    }
  }

  // Extends every segment over the free points next to it that lie within the trim distance of
  // its line and closer to it than to the neighbour's line, then refits; false when nothing grew.
  bool grow() {
    bool grown = false;
    auto& segs = out_.segments;
    const double trim = trim_distance();
    for (size_t i = 0; i < segs.size(); ++i) {
      ScanLineSegment& s = segs[i];
      const Line2* prev = i > 0 ? &segs[i - 1].line : nullptr;
      const Line2* next = i + 1 < segs.size() ? &segs[i + 1].line : nullptr;
      const int lo = i > 0 ? segs[i - 1].last + 1 : 0;
      const int hi = i + 1 < segs.size() ? segs[i + 1].first - 1 : n() - 1;
      const auto fits = [&](int k, const Line2* other) {
        const Vec2& q = p_[static_cast<size_t>(k)];
        const double d = std::abs(s.line.signed_distance(q));
        return ws_.usable[static_cast<size_t>(k)] && d <= trim &&
               (!other || d < std::abs(other->signed_distance(q)));
      };
      const ScanLineSegment before = s;
      while (s.last < hi && fits(s.last + 1, next)) ++s.last;
      while (s.first > lo && fits(s.first - 1, prev)) --s.first;
      if (s.first == before.first && s.last == before.last) continue;
      if (!fit(s)) s = before;
      grown |= s.first < before.first || s.last > before.last;
    }
    return grown;
  }

  /// |cos| of the angle between two segments' normals (1 = parallel).
  static double normal_cos(const ScanLineSegment& a, const ScanLineSegment& b) {
    return std::abs(a.line.normal.dot(b.line.normal));
  }

  // Stage 4 (paper): repeatedly merge the most parallel neighbouring pair below AON, refit.
  void merge_paper() {
    const double cos_aon = std::cos(deg2rad(cfg_.merge_angle_deg));
    auto& segs = out_.segments;
    while (segs.size() >= 2) {
      int best = -1;
      double best_cos = cos_aon;
      for (size_t i = 0; i + 1 < segs.size(); ++i) {
        const double c = normal_cos(segs[i], segs[i + 1]);
        if (c > best_cos) {
          best_cos = c;
          best = static_cast<int>(i);
        }
      }
      if (best < 0) break;
      ScanLineSegment merged;
      merged.first = segs[static_cast<size_t>(best)].first;
      merged.last = segs[static_cast<size_t>(best) + 1].last;
      if (!fit(merged)) break;
      segs[static_cast<size_t>(best)] = merged;
      segs.erase(segs.begin() + best + 1);
    }
  }

  // Stage 4 (robust): a fixed AON cannot tell a short noisy fragment (its direction is uncertain
  // by several degrees) from a real kink, so neighbours are merged when their union is one line
  // within the noise: the trimmed merged fit keeps (nearly) all points and its RMS residual stays
  // at the pooled RMS of the two parts. Parallel faces at different depths fail the test.
  void merge_robust() {
    const double min_cos =
        std::cos(deg2rad(std::max(cfg_.merge_angle_deg, cfg_.merge_candidate_deg)));
    auto& segs = out_.segments;
    size_t i = 0;
    while (i + 1 < segs.size()) {
      const ScanLineSegment &a = segs[i], &b = segs[i + 1];
      bool merged_ok = false;
      ScanLineSegment m;
      // A visible gap (several point spacings) separates two objects, e.g. neighbouring boxes
      // whose faces are nearly but not exactly aligned.
      const double spacing = std::max(a.length_mm() / std::max(1, a.support - 1),
                                      b.length_mm() / std::max(1, b.support - 1));
      const double gap =
          (p_[static_cast<size_t>(b.first)] - p_[static_cast<size_t>(a.last)]).norm();
      // Cheap necessary conditions first: nearly parallel, no gap, each centroid near the other
      // line; only then the trial fit of the union.
      const double t = out_.t_split_mm;
      if (normal_cos(a, b) > min_cos && gap <= cfg_.merge_gap_spacings * spacing &&
          std::abs(a.line.signed_distance(b.line.point)) <= t &&
          std::abs(b.line.signed_distance(a.line.point)) <= t) {
        m.first = a.first;
        m.last = b.last;
        const double na = a.support, nb = b.support;
        const double pooled =
            std::sqrt((na * a.line.rms * a.line.rms + nb * b.line.rms * b.line.rms) / (na + nb));
        merged_ok = fit(m) && m.support >= 0.95 * (na + nb) &&
                    m.line.rms <= cfg_.merge_rms_ratio * pooled + 0.1;
      }
      if (!merged_ok) {
        ++i;
        continue;
      }
      segs[i] = m;
      segs.erase(segs.begin() + static_cast<std::ptrdiff_t>(i) + 1);
      if (i > 0) --i;  // the grown segment may now merge with its left neighbour
    }
  }

  void merge() {
    if (robust_) {
      merge_robust();
      // Fragments dropped in stage 3 leave free points (often right at a corner): the merged
      // segments claim them, and may then merge further.
      bool grown = false;
      for (int pass = 0; pass < 4 && grow(); ++pass) grown = true;
      if (grown) merge_robust();
      int fitted = 0;
      for (const auto& s : out_.segments) fitted += s.support;
      out_.rejected_points = n() - fitted;
    } else {
      merge_paper();
    }
  }

  // Stage 5: eq. (3) evaluates both lines along the depth direction through the midpoint of the
  // two edge points; eq. (4) is the angle between the (sensor-facing) normals.
  void edges() {
    const auto& segs = out_.segments;
    for (size_t i = 0; i + 1 < segs.size(); ++i) {
      const ScanLineSegment &l = segs[i], &r = segs[i + 1];
      ScanLineEdge e;
      e.left = static_cast<int>(i);
      e.right = static_cast<int>(i + 1);
      e.position = 0.5 * (p_[static_cast<size_t>(l.last)] + p_[static_cast<size_t>(r.first)]);
      const Vec2 u = depth_direction(e.position, cfg_.depth);
      const auto along = [&](const Line2& line) {
        const double nu = line.normal.dot(u);
        const double dist = line.offset - line.normal.dot(e.position);
        return std::abs(nu) > 1e-3 ? dist / nu : -dist;
      };
      e.jump_mm = std::abs(along(l.line) - along(r.line));
      e.crease_deg = rad2deg(std::acos(std::clamp(l.line.normal.dot(r.line.normal), -1.0, 1.0)));
      out_.edges.push_back(e);
    }
  }

  std::span<const Vec2> p_;
  std::span<const double> depths_;  ///< per point: its depth along cfg_.depth
  const ScanLineConfig& cfg_;
  ScanLineWorkspace& ws_;
  ScanLineResult& out_;
  bool robust_;
};

}  // namespace

void segment_scan_line(std::span<const Vec2> points, const ScanLineConfig& config,
                       ScanLineWorkspace& workspace, ScanLineResult& out) {
  Segmenter(points, {}, config, workspace, out).run();
}

std::chrono::steady_clock::time_point segment_scan_line(std::span<const Vec2> points,
                                                        std::span<const double> ranges_mm,
                                                        const ScanLineConfig& config,
                                                        ScanLineWorkspace& workspace,
                                                        ScanLineResult& out) {
  if (!ranges_mm.empty() && ranges_mm.size() != points.size())
    throw std::invalid_argument("segment_scan_line: one range per point, or none");
  return Segmenter(points, ranges_mm, config, workspace, out).run();
}

ScanLineResult segment_scan_line(std::span<const Vec2> points, const ScanLineConfig& config) {
  ScanLineWorkspace ws;
  ScanLineResult out;
  segment_scan_line(points, config, ws, out);
  return out;
}

}  // namespace depal::algo
