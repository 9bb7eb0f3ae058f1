#include "depal/algorithms/corners.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#if defined(__SSE2__)
#include <emmintrin.h>
#endif

namespace depal::algo {

namespace {

double cross2(const Vec2& u, const Vec2& v) {
  return u.x() * v.y() - u.y() * v.x();
}

/// Unit direction of `line` oriented from `corner` toward `far_end`.
Vec2 side_direction(const Line2& line, const Vec2& corner, const Vec2& far_end) {
  return line.direction.dot(far_end - corner) >= 0.0 ? line.direction : Vec2(-line.direction);
}

/// A side refitted from the corner outward (CornerConfig::local_sigmas).
struct LocalSide {
  Line2 line;
  Vec2 mean = Vec2::Zero();
  Mat2 scatter = Mat2::Zero();
  int count = 0;
  Vec2 near = Vec2::Zero();  ///< the accepted point nearest the corner (scan order)
  Vec2 far = Vec2::Zero();   ///< the accepted point farthest from the corner
  int near_index = 0;        ///< index (into the points) of `near`
  int far_index = 0;         ///< index of `far`
  double sigma2 = 1.0;       ///< orthogonal variance of one point (mm^2), for the joint fit
};

Mat2 centred_scatter(const LineMoments& m) {
  const double mx = m.sx / m.w, my = m.sy / m.w;
  Mat2 s;
  s << m.sxx - m.w * mx * mx, m.sxy - m.w * mx * my, m.sxy - m.w * mx * my, m.syy - m.w * my * my;
  return s;
}

/// Orthogonal variance of one point at p on a line with unit normal n (sensor at the origin):
/// the range error projected on the normal, plus the floor.
double orthogonal_var(const CornerConfig& cfg, const Vec2& n, const Vec2& p) {
  const double np = n.dot(p);  // |p| cos(incidence)
  const double s2 = cfg.range_sigma_mm * cfg.range_sigma_mm;
  return s2 * (np * np / p.squaredNorm()) + cfg.local_floor_mm * cfg.local_floor_mm;
}

/// Whether p lies outside the prediction interval (k2 = local_sigmas^2) of the line fitted to
/// the points of `a` (w of them), for a point of orthogonal variance `var`: d^2 > k2 var
/// (1 + 1/w + t^2 / lmax), d and t the orthogonal and along-line offsets of p from the
/// centroid. With v = a.axis unnormalised: d^2 = (v x q)^2 / |v|^2, t^2 = (v . q)^2 / |v|^2;
/// multiplied out, the test needs no division nor square root (one per accepted point).
bool outside_prediction(const LineAxis& a, double w, const Vec2& p, double var, double k2) {
  const Vec2 q = p - a.centroid;
  const double vv = a.axis.squaredNorm();
  const double along = a.axis.dot(q), across = a.axis.x() * q.y() - a.axis.y() * q.x();
  return across * across * a.lmax * w > k2 * var * (vv * a.lmax * (w + 1.0) + w * along * along);
}

/// Relative margin within which a test evaluated in a cheaper form (squares instead of roots,
/// a bound instead of an angle) may disagree with its original expression by rounding: such
/// near ties are decided by the original expression, so the decisions stay the same.
constexpr double kTie = 1e-9;

/// |p - q| <= dist, on the squares except within rounding of a tie.
bool within_distance(const Vec2& p, const Vec2& q, double dist) {
  const double d2 = (p - q).squaredNorm(), limit2 = dist * dist;
  if (d2 < limit2 * (1.0 - kTie)) return true;
  if (d2 > limit2 * (1.0 + kTie)) return false;
  return (p - q).norm() <= dist;
}

/// Points tested per round of a local side's growth (see grow_side), two per SSE2 register.
constexpr int kLanes = 4;

/// Bit j: lane j (see test_lanes).
struct LaneTests {
  unsigned outside = 0, exact = 0;
  /// The point on the positive side of the fit's line (its signed distance > 0). For a miss
  /// (at least local_sigmas floor sigmas off the line) the sign of the axis' cross product is
  /// that of Line2::signed_distance: the two differ only by rounding and a positive scale.
  unsigned positive = 0;
  /// The moments' sums before lane j's point (j = 0..kLanes), as LineMoments::add makes them:
  /// after j joined points the growth's moments are state j.
  std::array<double, kLanes + 1> w{}, sx{}, sy{}, sxx{}, sxy{}, syy{};
};

#if defined(__SSE2__)
/// One round of a local side's growth: the prediction tests of up to kLanes points q_0..q_{L-1}
/// (L = count; the rest repeat q_{L-1} and are ignored), lane j against the fit through m's
/// points and q_0..q_{j-1}, as if all of them joined, two lanes per SSE2 register, so that the
/// lanes' square roots run side by side instead of each waiting for the previous point's fit.
/// outside_prediction's test is scaled to need no division: by W^4 / W (W = the fit's weight;
/// with W q = W (p - ref) - S and the centred scatter W C = W Sxx - Sx Sx, ..., the axis, lmax,
/// along, across and |axis|^2 scale by W, W, W^2, W^2 and W^2) and by |p|^2 (orthogonal_var's
/// cos^2 i = (n . p)^2 / |p|^2).
/// It rounds differently from outside_prediction: `exact` is clear for a lane within kTie of a tie,
/// and for a lane whose fit is degenerate (axis() nullopt, or of_scatter's fallback axis), so
/// grow_serial decides those and the decisions are the same. Most pairs of lanes join by a
/// sufficient test without the fit's axis (below), and skip the exact one.
LaneTests test_lanes(const LineMoments& m, const std::array<const Vec2*, kLanes>& q, int count,
                     const Vec2& normal, const CornerConfig& cfg) {
  LaneTests out;
  const double s2 = cfg.range_sigma_mm * cfg.range_sigma_mm,
               f2 = cfg.local_floor_mm * cfg.local_floor_mm,
               k2 = cfg.local_sigmas * cfg.local_sigmas;
  const auto scalar = [](double v) { return _mm_set1_pd(v); };
  const auto mul = [](__m128d a, __m128d b) { return _mm_mul_pd(a, b); };
  // The running sums before the pair's first lane (both halves), as LineMoments::add with
  // weight 1 makes them: w, sx, sy, sxx, sxy, syy. Kept in registers: pairs loaded from scalar
  // stores just made would wait for them (no store forwarding).
  __m128d run[6] = {scalar(m.w),   scalar(m.sx),  scalar(m.sy),
                    scalar(m.sxx), scalar(m.sxy), scalar(m.syy)};
  const std::array<double*, 6> states{out.w.data(),   out.sx.data(),  out.sy.data(),
                                      out.sxx.data(), out.sxy.data(), out.syy.data()};
  const auto test_pair = [&](size_t h) __attribute__((always_inline)) {
    const auto point = [&](size_t j) {
      return _mm_loadu_pd(q[std::min(j, static_cast<size_t>(count - 1))]->data());
    };
    const __m128d p0 = point(h), p1 = point(h + 1);
    const __m128d PX = _mm_unpacklo_pd(p0, p1), PY = _mm_unpackhi_pd(p0, p1);
    const __m128d DX = _mm_sub_pd(PX, scalar(m.ref.x())), DY = _mm_sub_pd(PY, scalar(m.ref.y()));
    // Lane h's sums are the running ones, lane h + 1's add lane h's terms: (s + 0, s + t_h);
    // adding (t_h, t_{h+1}) to those gives the running sums after the pair, (s + t_h) + t_{h+1}.
    const __m128d terms[6] = {scalar(1.0), DX, DY, mul(DX, DX), mul(DX, DY), mul(DY, DY)};
    __m128d sums[6];
    for (size_t i = 0; i < 6; ++i) {
      sums[i] = _mm_add_pd(run[i], _mm_unpacklo_pd(_mm_setzero_pd(), terms[i]));
      _mm_storeu_pd(states[i] + h, sums[i]);
      const __m128d after = _mm_add_pd(sums[i], terms[i]);
      run[i] = _mm_unpackhi_pd(after, after);
    }
    const auto [W, SX, SY, SXX, SXY, SYY] = sums;
    // W times LineMoments::axis' centred scatter
    const __m128d cxx = _mm_sub_pd(mul(W, SXX), mul(SX, SX)),
                  cxy = _mm_sub_pd(mul(W, SXY), mul(SX, SY)),
                  cyy = _mm_sub_pd(mul(W, SYY), mul(SY, SY));
    const __m128d tr = _mm_add_pd(cxx, cyy);
    // LineMoments::axis not nullopt: the centred scatter is more than rounding noise.
    const __m128d scattered = _mm_cmpgt_pd(tr, mul(mul(scalar(1e-12), W), _mm_add_pd(SXX, SYY)));
    // q = p - centroid scaled by W
    const __m128d qx = _mm_sub_pd(mul(W, DX), SX), qy = _mm_sub_pd(mul(W, DY), SY);
    // orthogonal_var times |p|^2
    const __m128d np = _mm_add_pd(mul(scalar(normal.x()), PX), mul(scalar(normal.y()), PY));
    const __m128d pp = _mm_add_pd(mul(PX, PX), mul(PY, PY));
    const __m128d var = _mm_add_pd(mul(scalar(s2), mul(np, np)), mul(scalar(f2), pp));
    // A sufficient test first, without the fit's axis (no root): in the frame of the segment's
    // line (unit normal n, direction u), the fit's axis is tilted by at most rho = |C_un| /
    // (C_uu - C_nn) (rad; C the centred scatter, |tan 2 phi| >= |2 phi|), so the point lies within
    // |q . n| + |q . u| rho of it; within the prediction interval's local_sigmas sigmas without
    // its along-line term, sqrt(1 + 1/W), by more than kTie, the point joins (the fit is not
    // degenerate either: C_uu - C_nn > 0 is at most the eigenvalues' difference). Scaled by
    // W^2 (C_uu - C_nn)^2 / W and |p|^2.
    const __m128d diff = _mm_sub_pd(cxx, cyy);
    const double nx = normal.x(), ny = normal.y(), a = ny * ny - nx * nx, b = nx * ny;
    const __m128d spread = _mm_sub_pd(mul(scalar(a), diff), mul(scalar(4.0 * b), cxy)),
                  tilt = _mm_add_pd(mul(scalar(a), cxy), mul(scalar(b), diff));
    const __m128d abs_mask = _mm_castsi128_pd(_mm_set1_epi64x(0x7fffffffffffffffLL));
    const auto abs = [&](__m128d v) { return _mm_and_pd(v, abs_mask); };
    const __m128d across_n = _mm_add_pd(mul(scalar(nx), qx), mul(scalar(ny), qy)),
                  along_u = _mm_sub_pd(mul(scalar(ny), qx), mul(scalar(nx), qy));
    const __m128d reach = _mm_add_pd(mul(abs(across_n), spread), mul(abs(along_u), abs(tilt)));
    const __m128d joins = _mm_and_pd(
        _mm_and_pd(scattered, _mm_cmpgt_pd(spread, mul(scalar(1e-18), W))),
        _mm_cmplt_pd(mul(mul(mul(reach, reach), pp), W),
                     mul(mul(mul(scalar(k2 * (1.0 - kTie)), var), _mm_add_pd(W, scalar(1.0))),
                         mul(mul(W, W), mul(spread, spread)))));
    if (_mm_movemask_pd(joins) == 3) {
      out.exact |= 3u << h;
      return;
    }
    // LineAxis::of_scatter, scaled by W
    const __m128d det = _mm_sub_pd(mul(cxx, cyy), mul(cxy, cxy));
    const __m128d disc =
        _mm_sqrt_pd(_mm_max_pd(_mm_sub_pd(mul(tr, tr), mul(scalar(4.0), det)), scalar(0.0)));
    const __m128d lmax = mul(scalar(0.5), _mm_add_pd(tr, disc));
    const __m128d v1x = _mm_sub_pd(lmax, cyy), v2y = _mm_sub_pd(lmax, cxx);
    const __m128d cxy2 = mul(cxy, cxy);
    const __m128d n1 = _mm_add_pd(mul(v1x, v1x), cxy2), n2 = _mm_add_pd(cxy2, mul(v2y, v2y));
    const __m128d first = _mm_cmpge_pd(n1, n2);
    const auto select = [&](__m128d a, __m128d b) {
      return _mm_or_pd(_mm_and_pd(first, a), _mm_andnot_pd(first, b));
    };
    const __m128d ax = select(v1x, cxy), ay = select(cxy, v2y), vv = select(n1, n2);
    const __m128d W2 = mul(W, W);  // for the degenerate axis test
    __m128d exact = _mm_and_pd(_mm_and_pd(scattered, _mm_cmpgt_pd(tr, mul(scalar(1e-18), W))),
                               _mm_cmpgt_pd(vv, mul(scalar(1e-300), W2)));
    // outside_prediction
    const __m128d along = _mm_add_pd(mul(ax, qx), mul(ay, qy)),
                  across = _mm_sub_pd(mul(ax, qy), mul(ay, qx));
    const __m128d lhs = mul(mul(mul(across, across), lmax), pp);
    const __m128d rhs =
        mul(mul(mul(scalar(k2), var), W),
            _mm_add_pd(mul(mul(vv, lmax), _mm_add_pd(W, scalar(1.0))), mul(along, along)));
    // Within kTie of a tie: grow_serial decides.
    exact = _mm_and_pd(exact, _mm_or_pd(_mm_cmpgt_pd(lhs, mul(rhs, scalar(1.0 + kTie))),
                                        _mm_cmplt_pd(lhs, mul(rhs, scalar(1.0 - kTie)))));
    out.outside |= static_cast<unsigned>(_mm_movemask_pd(_mm_cmpgt_pd(lhs, rhs))) << h;
    out.exact |= static_cast<unsigned>(_mm_movemask_pd(exact)) << h;
    out.positive |= static_cast<unsigned>(_mm_movemask_pd(_mm_cmpgt_pd(across, scalar(0.0)))) << h;
  };
  // The two pairs written out (a loop over them is not unrolled, and its sums go through memory).
  static_assert(kLanes == 4);
  test_pair(0);
  test_pair(2);
  for (size_t i = 0; i < 6; ++i) states[i][kLanes] = _mm_cvtsd_f64(run[i]);
  return out;
}
#endif

/// The growth of a local side over the points at(k), k = from..n-1 (scan order away from the
/// corner), from the seed moments m, one point at a time: a point joins while it lies within the
/// prediction interval (local_sigmas) of the line through the points before it; two misses in a
/// row on the same side of the line end the side. `line_m` holds the moments whose line tells a
/// miss's side (the seed's at first; the fit's at a miss, unless it is degenerate). Returns the
/// last accepted k (seed_last when none joined). It stops early, leaving m.w <= to_beat, once
/// the side cannot get more than to_beat points (a side that cannot win). This defines the
/// growth; grow_side is the same computed kLanes points at a time.
template <class At>
int grow_serial(const At& at, int from, int n, int seed_last, int to_beat, const Vec2& normal,
                const CornerConfig& cfg, LineMoments& m, LineMoments& line_m) {
  const double k2 = cfg.local_sigmas * cfg.local_sigmas;
  int far_k = seed_last, last_miss = 0;  // sign of the previous point's miss, 0 when it joined
  LineAxis fit = *m.axis();  // the fit so far, as its axis: its line is only needed on a miss
  for (int k = from; k < n && m.w + (n - k) > to_beat; ++k) {
    if (outside_prediction(fit, m.w, at(k), orthogonal_var(cfg, normal, at(k)), k2)) {
      if (m.axis()) line_m = m;
      const int sign = line_m.line()->signed_distance(at(k)) > 0.0 ? 1 : -1;
      if (sign == last_miss) break;
      last_miss = sign;
      continue;
    }
    last_miss = 0;
    m.add(at(k));
    far_k = k;
    if (const auto next = m.axis()) fit = *next;
  }
  return far_k;
}

#if defined(__SSE2__)
/// grow_serial, kLanes points per round (test_lanes): the same decisions, so the same side.
/// nullopt (m and line_m then undefined) when a lane's fit is degenerate: grow_serial's stale
/// fit is not reproduced lane by lane.
template <class At>
std::optional<int> grow_side(const At& at, int from, int n, int seed_last, int to_beat,
                             const Vec2& normal, const CornerConfig& cfg, LineMoments& m,
                             LineMoments& line_m) {
  int far_k = seed_last, last_miss = 0;
  for (int k = from; k < n && m.w + (n - k) > to_beat;) {
    const int count = std::min(kLanes, n - k);
    std::array<const Vec2*, kLanes> q{};
    for (int j = 0; j < count; ++j) q[static_cast<size_t>(j)] = &at(k + j);
    const LaneTests t = test_lanes(m, q, count, normal, cfg);
    int j = 0;
    while (j < count && (t.exact >> j & 1u) && !(t.outside >> j & 1u)) ++j;
    if (j > 0) {
      const auto s = static_cast<size_t>(j);
      m.w = t.w[s], m.sx = t.sx[s], m.sy = t.sy[s];
      m.sxx = t.sxx[s], m.sxy = t.sxy[s], m.syy = t.syy[s];
      far_k = k + j - 1;
      last_miss = 0;
    }
    if (j < count && !(t.exact >> j & 1u)) return std::nullopt;
    if (j < count) {  // a miss at k + j; the lanes after it assumed it joined
      line_m = m;
      const int sign = t.positive >> j & 1u ? 1 : -1;
      if (sign == last_miss) break;
      last_miss = sign;
    }
    k += std::min(j + 1, count);
  }
  return far_k;
}
#endif

/// Grows the side of segment s from its corner end (its last point when from_last): see
/// grow_side. Seeds at every point within max_end_gap_mm of the end (the first ones may lie on
/// the other face, across the corner); the longest side wins. The incidence comes from the
/// segment's line: a seed of three close points has no reliable direction.
std::optional<LocalSide> local_side(std::span<const Vec2> points, const ScanLineSegment& s,
                                    bool from_last, const CornerConfig& cfg) {
  const int n = s.last - s.first + 1;
  const auto index = [&](int k) { return from_last ? s.last - k : s.first + k; };
  const auto at = [&](int k) -> const Vec2& { return points[static_cast<size_t>(index(k))]; };
  const double k2 = cfg.local_sigmas * cfg.local_sigmas;
  std::optional<LocalSide> best;
  // Seeds at every point within max_end_gap_mm of the segment's end: the corner may lie that
  // far from a side's first point, and the points in between belong to the other side (the
  // split gives the corner's neighbourhood to one segment) or are mixed pixels.
  for (int start = 0; start < n && within_distance(at(start), at(0), cfg.max_end_gap_mm); ++start) {
    // Once a side has grown to the segment's far end, a later seed starts inside it and could
    // add at most the few points it missed (the common case: the first seed grows over the
    // whole segment).
    if (best && best->far_index == index(n - 1)) break;
    // A side from `start` has at most n - start points, and it must beat the best one.
    const int to_beat = best ? best->count : 0;
    if (n - start <= to_beat) break;
    // Seed: the first three points from `start`.
    LineMoments m{at(std::min(start, n - 1))};
    int k = start, seeded = 0;
    for (; k < n && seeded < 3; ++k) {
      m.add(at(k));
      ++seeded;
    }
    if (seeded < 3) break;
    const auto seed_axis = m.axis();
    if (!seed_axis) continue;
    // The seed itself must be one line within the noise: d^2 <= k2 var, with d = across / |axis|
    // (no line needed) except within rounding of a tie.
    bool ok = true;
    for (int j = start; j < k; ++j) {
      const Vec2 q = at(j) - seed_axis->centroid;
      const double across = seed_axis->axis.x() * q.y() - seed_axis->axis.y() * q.x();
      const double lhs = across * across, rhs = k2 * orthogonal_var(cfg, s.line.normal, at(j)) *
                                                seed_axis->axis.squaredNorm();
      if (lhs > rhs * (1.0 + kTie)) {
        ok = false;
      } else if (!(lhs < rhs * (1.0 - kTie))) {
        const double d = m.line()->signed_distance(at(j));
        ok &= d * d <= k2 * orthogonal_var(cfg, s.line.normal, at(j));
      }
    }
    if (!ok) continue;
    LineMoments grown = m, line_m = m;
    std::optional<int> far_k;
#if defined(__SSE2__)
    far_k = grow_side(at, k, n, k - 1, to_beat, s.line.normal, cfg, grown, line_m);
#endif
    if (!far_k) {
      grown = line_m = m;
      far_k = grow_serial(at, k, n, k - 1, to_beat, s.line.normal, cfg, grown, line_m);
    }
    m = grown;
    // The longest side wins (the first of equals): only a winner needs its line.
    if (static_cast<int>(m.w) <= to_beat) continue;
    const auto fitted = m.line();  // nullopt only for a degenerate fit: the last line then
    LocalSide out;
    out.line = fitted ? *fitted : *line_m.line();
    out.count = static_cast<int>(m.w);
    out.mean = m.ref + Vec2(m.sx, m.sy) / m.w;
    out.scatter = centred_scatter(m);
    out.near = at(start);
    out.far = at(*far_k);
    out.near_index = index(start);
    out.far_index = index(*far_k);
    out.sigma2 = orthogonal_var(cfg, out.line.normal, out.mean);
    best = out;
  }
  return best;
}

/// Variance of a side's fitted direction (rad^2): a point's orthogonal variance over the
/// scatter of the points along the side (the largest eigenvalue of their centred scatter).
double direction_var(const LocalSide& side) {
  const Mat2& S = side.scatter;
  const double half_trace = 0.5 * (S(0, 0) + S(1, 1));
  const double half_diff = 0.5 * (S(0, 0) - S(1, 1));
  const double along = half_trace + std::sqrt(half_diff * half_diff + S(0, 1) * S(0, 1));
  return along > 0.0 ? side.sigma2 / along : std::numeric_limits<double>::infinity();
}

/// Joint least squares of two perpendicular lines n . p = c1 (side 1) and (R n) . p = c2
/// (side 2), R = rotation by +90 deg, each side weighted by its inverse orthogonal variance:
/// minimise n^T (S1 / v1 + R^T S2 R / v2) n, the smallest eigenvector, in closed form: of a
/// symmetric 2x2 matrix it is perpendicular to the principal axis. Returns the corner
/// (intersection) and n.
std::pair<Vec2, Vec2> square_fit(const LocalSide& a, const LocalSide& b, const Vec2& n_guess) {
  const Mat2 &S1 = a.scatter, &S2 = b.scatter;  // R^T S2 R = [s2_11, -s2_01; -s2_01, s2_00]
  const auto axis = LineAxis::of_scatter(Vec2::Zero(), S1(0, 0) / a.sigma2 + S2(1, 1) / b.sigma2,
                                         S1(0, 1) / a.sigma2 - S2(0, 1) / b.sigma2,
                                         S1(1, 1) / a.sigma2 + S2(0, 0) / b.sigma2);
  // A vanishing M (no scatter) leaves every direction equally good.
  Vec2 n = axis ? Vec2(-axis->axis.y(), axis->axis.x()).normalized() : n_guess;
  if (n.dot(n_guess) < 0) n = -n;
  const Vec2 m(-n.y(), n.x());  // R n
  const double c1 = n.dot(a.mean), c2 = m.dot(b.mean);
  // n and m are orthonormal: the point with n.p = c1 and m.p = c2.
  return {Vec2(c1 * n + c2 * m), n};
}

/// The other side of a corner hypothesised at the corner end of side `a` (a box is a cuboid: the
/// other side is perpendicular to a): the points from index `start` on, stepping by `dir` away
/// from a, are tested against the line perpendicular to a, { p : d . p = t0 }, d = a's direction
/// pointing past the corner. Only t0 is estimated (the weighted mean of d . p over the accepted
/// points), so a side seen at grazing incidence by a few widely spaced beams needs no
/// well-conditioned line fit of its own. A point's variance along d is its range error projected
/// on d (small at grazing incidence: the range error lies along the side), the floor, and a's
/// direction uncertainty times the point's distance behind a's line. The first point must lie
/// within `gap` past a's last point; two misses in a row on the same side of the line end the
/// side (a jump to another surface), up to two leading misses are skipped (mixed pixels).
/// The accepted points of perpendicular_side: in `b` its count, near and far points; their
/// moments and the sum of their variances. With `stop_at` > 0 the walk stops once that many
/// points have joined (the first ones of the whole walk).
struct PerpendicularWalk {
  LocalSide b;
  LineMoments m;
  double sv = 0.0;
};
PerpendicularWalk perpendicular_walk(std::span<const Vec2> points, const LocalSide& a, int start,
                                     int dir, double gap, const CornerConfig& cfg,
                                     int stop_at = 0) {
  Vec2 d = a.line.direction;
  if (d.dot(a.near - a.far) < 0.0) d = -d;
  Vec2 n = a.line.normal;  // toward the sensor: behind the line is -n
  if (n.dot(a.mean) > 0.0) n = -n;
  const double sxx = d.dot(a.scatter * d);
  const double dir_var = sxx > 0.0 ? a.sigma2 / sxx : 0.0;  // of a's direction (rad^2)
  const double k2 = cfg.local_sigmas * cfg.local_sigmas;
  const double t_near = d.dot(a.near), floor2 = cfg.local_floor_mm * cfg.local_floor_mm;
  PerpendicularWalk walk;
  LocalSide& b = walk.b;
  LineMoments& m = walk.m;
  double sw = 0.0, swt = 0.0, &sv = walk.sv;
  double mean = 0.0, inv_sw = 0.0;  // swt / sw and 1 / sw, updated as points join
  double far_norm = 0.0;            // |b.far|
  int leading = 0, last_miss = 0;
  const int count = static_cast<int>(points.size());
  const double behind_min = -cfg.local_sigmas * std::sqrt(a.sigma2);
  for (int k = start; k >= 0 && k < count && (stop_at == 0 || b.count < stop_at); k += dir) {
    const Vec2& q = points[static_cast<size_t>(k)];
    const double t = d.dot(q), behind = n.dot(a.mean - q);
    // A first point beyond the gap or in front of a's line misses whatever its noise (the
    // common case at a segment's end): no root nor division.
    if (b.count == 0 && !(t <= t_near + gap && behind >= behind_min)) {
      if (++leading > 2) break;
      continue;
    }
    const double r = q.norm();
    const Vec2 beam = r > 0.0 ? Vec2(q / r) : q;  // q.normalized()
    const double along = cfg.range_sigma_mm * d.dot(beam);
    const double var = along * along + floor2 + dir_var * behind * behind;
    bool ok;
    double miss = 0.0;
    if (b.count == 0) {
      // t >= t_near - local_sigmas sqrt(var) on the squares, except within rounding of a tie.
      const double lead = t_near - t, lead2 = lead * lead, limit2 = k2 * var;
      const bool within =
          lead <= 0.0 || lead2 < limit2 * (1.0 - kTie) ||
          (!(lead2 > limit2 * (1.0 + kTie)) && t >= t_near - cfg.local_sigmas * std::sqrt(var));
      ok = within;
      miss = t - t_near;
    } else {
      miss = t - mean;
      ok = miss * miss <= k2 * (var + inv_sw);
      // A face is sampled densely where the beams meet it steeply and sparsely at grazing
      // incidence; a step far beyond that spacing (e.g. onto a wall behind, which the wide
      // tolerance of a long lever arm would let in) is a jump to another surface.
      const double cos_i = std::max(std::abs(d.dot(beam)), 0.02);
      const double step2 = (q - b.far).squaredNorm(), noise = cfg.local_sigmas * cfg.range_sigma_mm;
      // The angle between the two beams is at least its sine, |far x q| / (|far| |q|): a step
      // shorter than the bound with the sine, 2 |far x q| / (|far| |q| cos_i) |q| + noise (the
      // common case, tested multiplied by (|far| cos_i)^2), needs no atan2, root nor division.
      const double x = b.far.dot(q), y = cross2(b.far, q), fc = far_norm * cos_i;
      const double bound = (2.0 * std::abs(y) + noise * fc) * (1.0 - kTie);
      if (!(step2 * fc * fc < bound * bound)) {
        const double beam_step = std::abs(std::atan2(y, x));
        const double spacing = r * beam_step / cos_i;
        if (std::sqrt(step2) > 2.0 * spacing + noise) break;
      }
    }
    if (!ok) {
      if (b.count == 0) {
        if (++leading > 2) break;
        continue;
      }
      const int sign = miss > 0.0 ? 1 : -1;
      if (sign == last_miss) break;
      last_miss = sign;
      continue;
    }
    last_miss = 0;
    if (b.count == 0) {
      m.ref = q;
      b.near = q;
      b.near_index = k;
    }
    m.add(q);
    sw += 1.0 / var;
    swt += t / var;
    mean = swt / sw;
    inv_sw = 1.0 / sw;
    sv += var;
    ++b.count;
    b.far = q;
    b.far_index = k;
    far_norm = r;
  }
  return walk;
}

std::optional<LocalSide> perpendicular_side(std::span<const Vec2> points, const LocalSide& a,
                                            int start, int dir, double gap,
                                            const CornerConfig& cfg) {
  auto [b, m, sv] = perpendicular_walk(points, a, start, dir, gap, cfg);
  if (b.count < 2) return std::nullopt;
  const auto line = m.line();
  if (!line) return std::nullopt;
  b.line = *line;
  b.mean = m.ref + Vec2(m.sx, m.sy) / m.w;
  b.scatter = centred_scatter(m);
  b.sigma2 = sv / b.count;
  return b;
}

/// Whether perpendicular_side, run with segment s's own line (instead of its local side fit)
/// from the innermost point within max_end_gap_mm of its end and from the end itself, finds at
/// least min_side_points - 1 points both times: a necessary-in-practice pre-test that spares the
/// local refit at most segment ends (on 8000 simulated robust scans it refuses no hypothesis
/// that would be reported; the hypotheses it refuses are not listed in refused_corners).
bool perpendicular_side_possible(std::span<const Vec2> points, const ScanLineSegment& s,
                                 bool from_last, const CornerConfig& cfg) {
  const int end = from_last ? s.last : s.first, other = from_last ? s.first : s.last;
  const int dir = from_last ? 1 : -1;
  int start = end;
  while (start != other && within_distance(points[static_cast<size_t>(start - dir)],
                                           points[static_cast<size_t>(end)], cfg.max_end_gap_mm))
    start -= dir;
  LocalSide coarse;
  coarse.line = s.line;
  coarse.count = s.support;
  coarse.far = points[static_cast<size_t>(other)];
  coarse.far_index = other;
  coarse.mean = s.line.point;
  const double len = s.length_mm();
  coarse.scatter = (s.support * len * len / 12.0) * s.line.direction * s.line.direction.transpose();
  coarse.sigma2 = orthogonal_var(cfg, s.line.normal, s.line.point);
  const double gap = 2.0 * cfg.max_end_gap_mm + len / std::max(1, s.support - 1);
  // perpendicular_side's result without its line from `near`: enough points, and a line
  // through them. The walk stops at enough points when those already have a line (distinct
  // points: more of them, fewer than a scan has, cannot make the fit degenerate); otherwise it
  // walks on.
  const int needed = std::max(2, cfg.min_side_points - 1);
  const auto enough = [&](int near) {
    coarse.near = points[static_cast<size_t>(near)];
    coarse.near_index = near;
    const auto first = perpendicular_walk(points, coarse, near + dir, dir, gap, cfg, needed);
    if (first.b.count < needed) return false;
    return first.m.axis() ||
           perpendicular_walk(points, coarse, near + dir, dir, gap, cfg).m.axis().has_value();
  };
  // From the end itself (first: it fails more often) and from the innermost seed: the side's
  // own points past its innermost seed, which that walk accepts within its wide gap, are rarely
  // the other side's.
  return enough(end) && (start == end || enough(start));
}

#if defined(__SSE2__)
/// Two points' coordinates, lane 0 point k, lane 1 point k1.
struct PointLanes {
  __m128d x, y;
};
PointLanes load_points(std::span<const Vec2> points, int k, int k1) {
  const __m128d a = _mm_loadu_pd(points[static_cast<size_t>(k)].data()),
                b = _mm_loadu_pd(points[static_cast<size_t>(k1)].data());
  return {_mm_unpacklo_pd(a, b), _mm_unpackhi_pd(a, b)};
}
#endif

/// False when the beam to p (|p| = r) certainly does not return from farther than
/// see_through_mm beyond where its ray enters the claimed box through side i (corner c, unit
/// direction s[i], length len[i], cs[i] = c x s[i], c_norm = |c|): clip_by_free_space's test on the
/// unnormalised ray, with no division (entry = r cs / (p x s), u = (c x p) / (p x s)), by more than
/// rounding. Most beams are the sides' own returns, which this rules out.
#if defined(__SSE2__)
/// The beams to two points (lanes, r their norms), without branches: bit j for lane j.
unsigned may_see_through(const PointLanes& p, __m128d r, const Vec2& c, double c_norm,
                         const std::array<Vec2, 2>& s, const std::array<double, 2>& cs,
                         const std::array<double, 2>& len, double see_through) {
  const auto set = [](double v) { return _mm_set1_pd(v); };
  const auto mul = [](__m128d a, __m128d b) { return _mm_mul_pd(a, b); };
  const __m128d zero = _mm_setzero_pd(), ones = _mm_cmpeq_pd(zero, zero);
  const __m128d abs_mask = _mm_castsi128_pd(_mm_set1_epi64x(0x7fffffffffffffffLL));
  const __m128d cp = _mm_sub_pd(mul(set(c.x()), p.y), mul(set(c.y()), p.x)),
                slack = _mm_add_pd(set(1e-6), mul(set(kTie), r));
  __m128d may = zero;
  for (size_t i = 0; i < 2; ++i) {
    const __m128d den = _mm_sub_pd(mul(p.x, set(s[i].y())), mul(p.y, set(s[i].x())));
    const __m128d abs_den = _mm_and_pd(den, abs_mask), positive = _mm_cmpgt_pd(den, zero);
    const __m128d sign =
        _mm_or_pd(_mm_and_pd(positive, set(1.0)), _mm_andnot_pd(positive, set(-1.0)));
    const __m128d along = _mm_cmple_pd(abs_den, mul(set(1e-4), r));
    const __m128d behind_sensor = _mm_cmple_pd(mul(set(cs[i]), sign), zero);
    const __m128d before_corner = _mm_cmplt_pd(mul(cp, sign), mul(set(-kTie * (1.0 + c_norm)), r));
    const __m128d past_side = _mm_cmpgt_pd(
        _mm_and_pd(cp, abs_mask),
        _mm_add_pd(mul(mul(set(len[i]), abs_den), set(1.0 + kTie)), mul(set(kTie), r)));
    const __m128d no_gap =
        _mm_cmpge_pd(mul(mul(r, set(cs[i])), sign),
                     mul(_mm_add_pd(_mm_sub_pd(r, set(see_through)), slack), abs_den));
    const __m128d ruled_out =
        _mm_or_pd(_mm_or_pd(behind_sensor, before_corner), _mm_or_pd(past_side, no_gap));
    may = _mm_or_pd(may, _mm_or_pd(along, _mm_andnot_pd(ruled_out, ones)));
  }
  return static_cast<unsigned>(_mm_movemask_pd(may));
}
#else
bool may_see_through(const Vec2& p, double r, const Vec2& c, double c_norm,
                     const std::array<Vec2, 2>& s, const std::array<double, 2>& cs,
                     const std::array<double, 2>& len, double see_through) {
  const double cp = cross2(c, p), slack = 1e-6 + kTie * r;
  for (size_t i = 0; i < 2; ++i) {
    const double den = cross2(p, s[i]);
    if (std::abs(den) <= 1e-4 * r) return true;  // (nearly) along the side: the exact test
    const double sign = den > 0.0 ? 1.0 : -1.0;
    const bool behind_sensor = cs[i] * sign <= 0.0;                     // entry <= 0
    const bool before_corner = cp * sign < -kTie * (1.0 + c_norm) * r;  // u < 0
    const bool past_side = std::abs(cp) > len[i] * std::abs(den) * (1.0 + kTie) + kTie * r;
    const bool no_gap = r * cs[i] * sign >= (r - see_through + slack) * std::abs(den);
    if (!(behind_sensor || before_corner || past_side || no_gap)) return true;
  }
  return false;
}
#endif

/// Free space: a beam (points [lo, hi]) whose ray enters the claimed box through one of its two
/// sides (corner c, unit directions s, seen lengths len) but returns from farther than that
/// entry by more than cfg.see_through_mm, and from behind that side by more than the noise
/// (cfg.local_sigmas orthogonal sigmas), went through where the box would be: that side ends
/// before it. Each side's length is cut back to its farthest point (`side_points`, index
/// ranges) before the first such beam; a side without one keeps its length.
void clip_by_free_space(std::span<const Vec2> points, int lo, int hi, const Vec2& c,
                        const std::array<Vec2, 2>& s, std::array<double, 2>& len,
                        const std::array<std::pair<int, int>, 2>& side_points,
                        const CornerConfig& cfg) {
  std::array<double, 2> clip{std::numeric_limits<double>::infinity(),
                             std::numeric_limits<double>::infinity()};
  const std::array<double, 2> cs{cross2(c, s[0]), cross2(c, s[1])};
  const double c_norm = c.norm();
  // The test of the beam to point k, for the beams may_see_through does not rule out.
  const auto test = [&](int k) {
    const Vec2& p = points[static_cast<size_t>(k)];
    const double r = p.norm();
    const Vec2 b = p / r;
    double entry = std::numeric_limits<double>::infinity(), at_u = 0.0;
    size_t side = 0;
    for (size_t i = 0; i < 2; ++i) {
      const double den = cross2(b, s[i]);
      if (std::abs(den) < 1e-9) continue;
      const double at = cross2(c, s[i]) / den, u = cross2(c, b) / den;
      if (at > 0.0 && u >= 0.0 && u <= len[i] && at < entry) {
        entry = at;
        at_u = u;
        side = i;
      }
    }
    if (!(r > entry + cfg.see_through_mm)) return;
    // Behind side i is along the other side's direction.
    const Vec2& inward = s[1 - side];
    const double depth = inward.dot(p - c);
    const Vec2 normal(-s[side].y(), s[side].x());
    if (depth * depth <= cfg.local_sigmas * cfg.local_sigmas * orthogonal_var(cfg, normal, p))
      return;
    clip[side] = std::min(clip[side], at_u);
  };
  const int first = std::max(0, lo), last = std::min(hi, static_cast<int>(points.size()) - 1);
#if defined(__SSE2__)
  for (int k = first; k <= last; k += 2) {  // two beams at a time
    const int k1 = std::min(k + 1, last);
    const PointLanes p = load_points(points, k, k1);
    const __m128d r = _mm_sqrt_pd(_mm_add_pd(_mm_mul_pd(p.x, p.x), _mm_mul_pd(p.y, p.y)));
    unsigned may = may_see_through(p, r, c, c_norm, s, cs, len, cfg.see_through_mm) &
                   static_cast<unsigned>(_mm_movemask_pd(_mm_cmpgt_pd(r, _mm_setzero_pd())));
    if (k1 == k) may &= 1u;
    if (may & 1u) test(k);
    if (may & 2u) test(k1);
  }
#else
  for (int k = first; k <= last; ++k) {
    const Vec2& p = points[static_cast<size_t>(k)];
    const double r = p.norm();
    if (r > 0.0 && may_see_through(p, r, c, c_norm, s, cs, len, cfg.see_through_mm)) test(k);
  }
#endif
  for (size_t i = 0; i < 2; ++i) {
    if (!(clip[i] < len[i])) continue;
    const auto [from, to] = side_points[i];
    double seen = 0.0;
    for (int k = std::min(from, to); k <= std::max(from, to); ++k) {
      const double u = s[i].dot(points[static_cast<size_t>(k)] - c);
      if (u < clip[i]) seen = std::max(seen, u);
    }
    len[i] = seen;
  }
}

/// True when more than half of the points [from, to] within `len` of c lie off the side through c
/// along unit s by more than cfg.line_sigmas times their noise, (range_sigma_mm * cos i)^2 +
/// line_floor_mm^2: the range error along the beam projected across the side. A real face's
/// points scatter along their beams by the range error; a "line" through points of different
/// surfaces (a mixed pixel and a far return next to a face's end) can be straight across itself
/// within local_floor_mm at grazing incidence, but not within its range noise.
bool not_a_line(std::span<const Vec2> points, int from, int to, const Vec2& c, const Vec2& s,
                double len, const CornerConfig& cfg) {
  const Vec2 normal(-s.y(), s.x());
  int total = 0, off = 0;
  for (int k = std::min(from, to); k <= std::max(from, to); ++k) {
    const Vec2& p = points[static_cast<size_t>(k)];
    if (s.dot(p - c) > len) continue;
    ++total;
    // |d| > line_sigmas * sd on the squares multiplied by |p|^2 (cos_i = |normal . p| / |p|):
    // no square root nor division, except within rounding of a tie.
    const double d = normal.dot(p - c), np = normal.dot(p), pp = p.squaredNorm();
    const double lhs = d * d * pp, rhs = cfg.line_sigmas * cfg.line_sigmas *
                                         (cfg.range_sigma_mm * cfg.range_sigma_mm * np * np +
                                          cfg.line_floor_mm * cfg.line_floor_mm * pp);
    if (lhs > rhs * (1.0 + kTie)) {
      ++off;
    } else if (!(lhs < rhs * (1.0 - kTie))) {
      const double cos_i = std::abs(normal.dot(p.normalized()));
      const double sd = std::hypot(cfg.range_sigma_mm * cos_i, cfg.line_floor_mm);
      off += std::abs(normal.dot(p - c)) > cfg.line_sigmas * sd;
    }
  }
  return 2 * off > total;
}

/// Refits `side` from its points [near, far] that lie on the side through c along unit s within
/// `len` of c and within the noise of that line; false when fewer than 3 remain.
bool clip_side(std::span<const Vec2> points, const Vec2& c, const Vec2& s, double len,
               const CornerConfig& cfg, LocalSide& side) {
  const Vec2 normal(-s.y(), s.x());
  const double k2 = cfg.local_sigmas * cfg.local_sigmas;
  LineMoments m{c};
  LocalSide out;
  double near_u = std::numeric_limits<double>::infinity(), far_u = -near_u;
  for (int k = std::min(side.near_index, side.far_index);
       k <= std::max(side.near_index, side.far_index); ++k) {
    const Vec2& p = points[static_cast<size_t>(k)];
    const double u = s.dot(p - c), d = normal.dot(p - c);
    if (u > len || d * d > k2 * orthogonal_var(cfg, normal, p)) continue;
    m.add(p);
    ++out.count;
    if (u < near_u) near_u = u, out.near = p, out.near_index = k;
    if (u > far_u) far_u = u, out.far = p, out.far_index = k;
  }
  const auto line = m.line();
  if (out.count < cfg.min_side_points || !line) return false;
  out.line = *line;
  out.mean = m.ref + Vec2(m.sx, m.sy) / m.w;
  out.scatter = centred_scatter(m);
  out.sigma2 = orthogonal_var(cfg, line->normal, out.mean);
  side = out;
  return true;
}

/// The corner of sides a (earlier in scan order) and b, or the reason it is refused. Both sides
/// are the free local fits (magnitude_rad compares them); position and directions come from the
/// joint square fit when configured.
CornerRefusal assemble(std::span<const Vec2> points, const LocalSide& side_a,
                       const LocalSide& side_b, const CornerConfig& config, Corner& k) {
  if (side_a.count < config.min_side_points || side_b.count < config.min_side_points)
    return CornerRefusal::kFewPoints;
  std::array<LocalSide, 2> sides{side_a, side_b};
  for (int pass = 0;; ++pass) {
    const LocalSide &a = sides[0], &b = sides[1];
    const double crease = rad2deg(std::acos(std::abs(a.line.normal.dot(b.line.normal))));
    if (std::abs(crease - 90.0) > config.right_angle_tolerance_deg)
      return CornerRefusal::kNotSquare;
    const double off_square = deg2rad(crease - 90.0),
                 allowance = deg2rad(config.square_allowance_deg);
    if (config.square_fit &&
        off_square * off_square > config.square_sigmas * config.square_sigmas *
                                      (direction_var(a) + direction_var(b) + allowance * allowance))
      return CornerRefusal::kNotSquare;
    const auto x = intersect(a.line, b.line);
    if (!x) return CornerRefusal::kNotSquare;
    Vec2 c = *x;
    const Vec2 e1 = side_direction(a.line, c, a.far), e2 = side_direction(b.line, c, b.far);
    k.magnitude_rad = std::acos(std::clamp(e1.dot(e2), -1.0, 1.0));
    k.crease_deg = crease;
    Vec2 s1 = e1, s2 = e2;
    if (config.square_fit) {
      const auto [corner, n] = square_fit(a, b, a.line.normal);
      c = corner;
      // Side 1 runs along line 1 (perpendicular to n), side 2 along n.
      s1 = Vec2(n.y(), -n.x());
      if (s1.dot(e1) < 0) s1 = -s1;
      s2 = e2.dot(n) >= 0 ? n : Vec2(-n);
    }
    // The corner must lie where the sides begin: within the end gap (plus one point spacing of
    // a sparse, grazing side) of each side's first point.
    const auto spacing = [](const LocalSide& side) {
      return (side.far - side.near).norm() / std::max(1, side.count - 1);
    };
    if ((c - a.near).norm() > config.max_end_gap_mm + spacing(a) ||
        (c - b.near).norm() > config.max_end_gap_mm + spacing(b))
      return CornerRefusal::kOffSides;
    const std::array<Vec2, 2> dirs{s1, s2};
    std::array<double, 2> len{s1.dot(a.far - c), s2.dot(b.far - c)};
    if (len[0] < config.min_side_mm || len[1] < config.min_side_mm)
      return CornerRefusal::kShortSide;
    // Both faces must face the sensor (at the origin): face 1's outward normal is -s2, so the
    // sensor sees it when (0 - c) . (-s2) > 0; likewise face 2.
    if (s2.dot(c) <= 0.0 || s1.dot(c) <= 0.0) return CornerRefusal::kNotConvex;
    const std::array<double, 2> before = len;
    const int lo = std::min(a.far_index, b.far_index), hi = std::max(a.far_index, b.far_index);
    clip_by_free_space(points, lo, hi, c, dirs, len,
                       {{{a.near_index, a.far_index}, {b.near_index, b.far_index}}}, config);
    if (len[0] < config.min_side_mm || len[1] < config.min_side_mm)
      return CornerRefusal::kSeeThrough;
    if (pass == 0 && (len[0] < before[0] || len[1] < before[1])) {
      // A side ran on past where free space shows its face ends: refit it without those points.
      bool ok = true;
      for (size_t i = 0; i < 2; ++i)
        if (len[i] < before[i]) ok &= clip_side(points, c, dirs[i], len[i], config, sides[i]);
      if (!ok) return CornerRefusal::kSeeThrough;
      continue;
    }
    for (size_t i = 0; i < 2; ++i)
      if (not_a_line(points, sides[i].near_index, sides[i].far_index, c, dirs[i], len[i], config))
        return CornerRefusal::kNotALine;
    k.position = c;
    k.side_rad = {std::atan2(s1.y(), s1.x()), std::atan2(s2.y(), s2.x())};
    k.side_length_mm = len;
    return CornerRefusal::kNone;
  }
}

void refuse(std::vector<RefusedCorner>* refused, int left, int right, const Vec2& at,
            CornerRefusal why) {
  if (refused) refused->push_back({left, right, at, why});
}

/// Index of the segment holding point `index`, -1 when none does.
int segment_of(const ScanLineResult& seg, int index) {
  for (size_t i = 0; i < seg.segments.size(); ++i)
    if (seg.segments[i].first <= index && index <= seg.segments[i].last) return static_cast<int>(i);
  return -1;
}

}  // namespace

const char* to_string(CornerRefusal r) {
  switch (r) {
    case CornerRefusal::kNone:
      return "none";
    case CornerRefusal::kJump:
      return "jump";
    case CornerRefusal::kEndGap:
      return "end gap";
    case CornerRefusal::kNotConvex:
      return "not convex";
    case CornerRefusal::kShortSide:
      return "short side";
    case CornerRefusal::kFewPoints:
      return "few points";
    case CornerRefusal::kNotSquare:
      return "not square";
    case CornerRefusal::kOffSides:
      return "off sides";
    case CornerRefusal::kSeeThrough:
      return "see-through";
    case CornerRefusal::kNotALine:
      return "not a line";
    case CornerRefusal::kDuplicate:
      return "duplicate";
  }
  return "?";
}

void detect_corners(std::span<const Vec2> points, const ScanLineResult& seg,
                    const CornerConfig& config, std::vector<Corner>& out,
                    std::vector<RefusedCorner>* refused) {
  out.clear();
  if (refused) refused->clear();
  const bool robust = config.method == SegmentationMethod::kRobust;
  // Robust: segment ends already forming a corner ([0]: the segment's first point end), and the
  // local side fit of each end, computed once (the edge and the side-end hypotheses share it).
  // Per-thread scratch reused from scan to scan: no allocation once grown.
  thread_local std::vector<std::array<bool, 2>> used;
  thread_local std::vector<std::array<std::optional<std::optional<LocalSide>>, 2>> sides;
  used.assign(robust ? seg.segments.size() : 0, {false, false});
  sides.assign(used.size(), {});
  const auto side_at = [&](int i, bool from_last) -> const std::optional<LocalSide>& {
    auto& cached = sides[static_cast<size_t>(i)][from_last ? 1 : 0];
    if (!cached)
      cached = local_side(points, seg.segments[static_cast<size_t>(i)], from_last, config);
    return *cached;
  };
  for (const ScanLineEdge& e : seg.edges) {
    if (std::abs(e.crease_deg - 90.0) > config.right_angle_tolerance_deg) continue;
    const ScanLineSegment& l = seg.segments[static_cast<size_t>(e.left)];
    const ScanLineSegment& r = seg.segments[static_cast<size_t>(e.right)];
    Vec2 c = e.position;
    if (!robust && e.jump_mm > config.max_jump_mm) {
      refuse(refused, e.left, e.right, c, CornerRefusal::kJump);
      continue;
    }
    if (robust) {
      // eq. (3) is ill-conditioned for a side seen at grazing incidence: test the gap between
      // the two segments' ends instead.
      const auto x = intersect(l.line, r.line);
      if ((l.end - r.start).norm() > config.max_end_gap_mm || !x ||
          (*x - l.end).norm() > config.max_end_gap_mm ||
          (*x - r.start).norm() > config.max_end_gap_mm) {
        refuse(refused, e.left, e.right, c, CornerRefusal::kEndGap);
        continue;
      }
      c = *x;
    }
    // Scan order: the left segment ends and the right one starts at the corner.
    const Vec2 far_l = l.start, far_r = r.end;
    // Convex: each far end lies behind the other side's (sensor-facing) line.
    const double behind = 0.5 * config.min_side_mm;
    if (l.line.signed_distance(far_r) > -behind || r.line.signed_distance(far_l) > -behind) {
      refuse(refused, e.left, e.right, c, CornerRefusal::kNotConvex);
      continue;
    }
    const Vec2 d1 = side_direction(l.line, c, far_l), d2 = side_direction(r.line, c, far_r);
    const double len1 = d1.dot(far_l - c), len2 = d2.dot(far_r - c);
    if (len1 < config.min_side_mm || len2 < config.min_side_mm) {
      refuse(refused, e.left, e.right, c, CornerRefusal::kShortSide);
      continue;
    }
    Corner k;
    if (robust) {
      const auto& ls = side_at(e.left, true);
      const auto& rs = side_at(e.right, false);
      const CornerRefusal why =
          ls && rs ? assemble(points, *ls, *rs, config, k) : CornerRefusal::kFewPoints;
      if (why != CornerRefusal::kNone) {
        refuse(refused, e.left, e.right, c, why);
        continue;
      }
      used[static_cast<size_t>(e.left)][1] = used[static_cast<size_t>(e.right)][0] = true;
    } else {
      k.magnitude_rad = std::acos(std::clamp(d1.dot(d2), -1.0, 1.0));
      k.position = c;
      k.side_rad = {std::atan2(d1.y(), d1.x()), std::atan2(d2.y(), d2.x())};
      k.side_length_mm = {len1, len2};
      k.crease_deg = e.crease_deg;
    }
    k.left_segment = e.left;
    k.right_segment = e.right;
    k.jump_mm = e.jump_mm;
    out.push_back(k);
  }
  if (!robust) return;
  // Robust: a corner hypothesis at every other end of a well-supported side, whose other side
  // is read off the points past that end (perpendicular_side), whether the segmentation made a
  // segment of them or not (a side seen at grazing incidence by a few widely spaced beams).
  const size_t edge_corners = out.size();
  for (size_t i = 0; i < seg.segments.size(); ++i) {
    for (const bool from_last : {true, false}) {
      if (used[i][from_last ? 1 : 0]) continue;
      const int dir = from_last ? 1 : -1;
      // Cheap pre-test with the segment's own line (no local refit): most ends are the layer's
      // outline or a jump to a farther face, past which no perpendicular side starts.
      if (!perpendicular_side_possible(points, seg.segments[i], from_last, config)) continue;
      const auto& a = side_at(static_cast<int>(i), from_last);
      if (!a || a->count < config.min_long_side_points) continue;
      const double gap =
          config.max_end_gap_mm + (a->far - a->near).norm() / std::max(1, a->count - 1);
      const auto b = perpendicular_side(points, *a, a->near_index + dir, dir, gap, config);
      const int self = static_cast<int>(i);
      if (!b) {
        refuse(refused, from_last ? self : -1, from_last ? -1 : self, a->near,
               CornerRefusal::kFewPoints);
        continue;
      }
      const int other = segment_of(seg, b->near_index);
      const int left = from_last ? self : other, right = from_last ? other : self;
      Corner k;
      const CornerRefusal why =
          from_last ? assemble(points, *a, *b, config, k) : assemble(points, *b, *a, config, k);
      if (why != CornerRefusal::kNone) {
        refuse(refused, left, right, a->near, why);
        continue;
      }
      // The same corner from the other side's end, or next to an edge corner.
      const bool duplicate = std::any_of(out.begin(), out.end(), [&](const Corner& o) {
        return (o.position - k.position).norm() <= config.max_end_gap_mm;
      });
      if (duplicate) {
        refuse(refused, left, right, k.position, CornerRefusal::kDuplicate);
        continue;
      }
      k.left_segment = left;
      k.right_segment = right;
      k.jump_mm = 0.0;
      out.push_back(k);
    }
  }
  if (out.size() > edge_corners) {
    // Scan order: by the angle of the corner seen from the sensor.
    std::sort(out.begin(), out.end(), [](const Corner& p, const Corner& q) {
      return std::atan2(p.position.y(), p.position.x()) <
             std::atan2(q.position.y(), q.position.x());
    });
  }
}

std::vector<Corner> detect_corners(std::span<const Vec2> points, const ScanLineResult& segmentation,
                                   const CornerConfig& config) {
  std::vector<Corner> out;
  detect_corners(points, segmentation, config, out);
  return out;
}

}  // namespace depal::algo
