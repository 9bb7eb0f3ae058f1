#include "depal/algorithms/corners.hpp"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <optional>

namespace depal::algo {

namespace {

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

/// Grows the side of segment s from its corner end (its last point when from_last): a point
/// joins while it lies within the prediction interval (local_sigmas) of the line through the
/// points before it; two misses in a row on the same side of the line (a step to another face,
/// not noise) end the side. Seeds at the first, second and third point (the first ones may lie
/// on the other face, across the corner); the longest side wins. The incidence comes from the
/// segment's line: a seed of three close points has no reliable direction.
std::optional<LocalSide> local_side(std::span<const Vec2> points, const ScanLineSegment& s,
                                    bool from_last, const CornerConfig& cfg) {
  const int n = s.last - s.first + 1;
  const auto at = [&](int k) -> const Vec2& {
    return points[static_cast<size_t>(from_last ? s.last - k : s.first + k)];
  };
  const double k2 = cfg.local_sigmas * cfg.local_sigmas;
  std::optional<LocalSide> best;
  for (int start = 0; start < 3; ++start) {
    // A side seeded at `start` has at most n - start points: once the best has that many, no
    // later seed can win (the common case: the first seed grows over the whole segment).
    if (best && best->count >= n - start) break;
    // Seed: the first three points from `start`.
    LineMoments m{at(std::min(start, n - 1))};
    int k = start, seeded = 0;
    Vec2 near = Vec2::Zero(), far = Vec2::Zero();
    for (; k < n && seeded < 3; ++k) {
      if (seeded == 0) near = at(k);
      m.add(at(k));
      far = at(k);
      ++seeded;
    }
    if (seeded < 3) break;
    auto line = m.line();
    if (!line) continue;
    // The seed itself must be one line within the noise.
    bool ok = true;
    for (int j = start; j < k; ++j) {
      const double d = line->signed_distance(at(j));
      ok &= d * d <= k2 * orthogonal_var(cfg, s.line.normal, at(j));
    }
    if (!ok) continue;
    int last_miss = 0;  // sign of the previous point's miss, 0 when it joined
    // The fit through the points so far, as its axis: its line is only needed on a miss.
    LineAxis fit = *m.axis();
    for (; k < n; ++k) {
      if (outside_prediction(fit, m.w, at(k), orthogonal_var(cfg, s.line.normal, at(k)), k2)) {
        if (const auto current = m.line()) line = current;
        const int sign = line->signed_distance(at(k)) > 0.0 ? 1 : -1;
        if (sign == last_miss) break;
        last_miss = sign;
        continue;
      }
      last_miss = 0;
      m.add(at(k));
      far = at(k);
      if (const auto next = m.axis()) fit = *next;
    }
    if (const auto current = m.line()) line = current;
    LocalSide out;
    out.line = *line;
    out.count = static_cast<int>(m.w);
    out.mean = m.ref + Vec2(m.sx, m.sy) / m.w;
    out.scatter = centred_scatter(m);
    out.near = near;
    out.far = far;
    out.sigma2 = orthogonal_var(cfg, line->normal, out.mean);
    if (!best || out.count > best->count) best = out;
  }
  return best;
}

/// Joint least squares of two perpendicular lines n . p = c1 (side 1) and (R n) . p = c2
/// (side 2), R = rotation by +90 deg, each side weighted by its inverse orthogonal variance:
/// minimise n^T (S1 / v1 + R^T S2 R / v2) n, the smallest eigenvector. Returns the corner
/// (intersection) and n.
std::pair<Vec2, Vec2> square_fit(const LocalSide& a, const LocalSide& b, const Vec2& n_guess) {
  Mat2 R;
  R << 0, -1, 1, 0;
  const Mat2 M = a.scatter / a.sigma2 + R.transpose() * b.scatter * R / b.sigma2;
  Eigen::SelfAdjointEigenSolver<Mat2> es(M);
  Vec2 n = es.eigenvectors().col(0);
  if (n.dot(n_guess) < 0) n = -n;
  const Vec2 m = R * n;
  const double c1 = n.dot(a.mean), c2 = m.dot(b.mean);
  // n and m are orthonormal: the point with n.p = c1 and m.p = c2.
  return {Vec2(c1 * n + c2 * m), n};
}

}  // namespace

void detect_corners(std::span<const Vec2> points, const ScanLineResult& seg,
                    const CornerConfig& config, std::vector<Corner>& out) {
  out.clear();
  const bool robust = config.method == SegmentationMethod::kRobust;
  for (const ScanLineEdge& e : seg.edges) {
    if (std::abs(e.crease_deg - 90.0) > config.right_angle_tolerance_deg) continue;
    const ScanLineSegment& l = seg.segments[static_cast<size_t>(e.left)];
    const ScanLineSegment& r = seg.segments[static_cast<size_t>(e.right)];
    Vec2 c = e.position;
    if (!robust && e.jump_mm > config.max_jump_mm) continue;
    if (robust) {
      // eq. (3) is ill-conditioned for a side seen at grazing incidence: test the gap between
      // the two segments' ends instead.
      if ((l.end - r.start).norm() > config.max_end_gap_mm) continue;
      const auto x = intersect(l.line, r.line);
      if (!x) continue;
      c = *x;
      if ((c - l.end).norm() > config.max_end_gap_mm ||
          (c - r.start).norm() > config.max_end_gap_mm)
        continue;
    }
    // Scan order: the left segment ends and the right one starts at the corner.
    const Vec2 far_l = l.start, far_r = r.end;
    // Convex: each far end lies behind the other side's (sensor-facing) line.
    const double behind = 0.5 * config.min_side_mm;
    if (l.line.signed_distance(far_r) > -behind || r.line.signed_distance(far_l) > -behind)
      continue;
    const Vec2 d1 = side_direction(l.line, c, far_l), d2 = side_direction(r.line, c, far_r);
    double len1 = d1.dot(far_l - c), len2 = d2.dot(far_r - c);
    if (len1 < config.min_side_mm || len2 < config.min_side_mm) continue;
    Corner k;
    k.magnitude_rad = std::acos(std::clamp(d1.dot(d2), -1.0, 1.0));
    Vec2 s1 = d1, s2 = d2;
    if (robust) {
      const auto ls = local_side(points, l, true, config);
      const auto rs = local_side(points, r, false, config);
      if (!ls || !rs || ls->count < config.min_side_points || rs->count < config.min_side_points)
        continue;
      const double crease = rad2deg(std::acos(std::abs(ls->line.normal.dot(rs->line.normal))));
      if (std::abs(crease - 90.0) > config.right_angle_tolerance_deg) continue;
      const auto x = intersect(ls->line, rs->line);
      if (!x) continue;
      c = *x;
      const Vec2 e1 = side_direction(ls->line, c, ls->far),
                 e2 = side_direction(rs->line, c, rs->far);
      k.magnitude_rad = std::acos(std::clamp(e1.dot(e2), -1.0, 1.0));
      s1 = e1;
      s2 = e2;
      if (config.square_fit) {
        const auto [corner, n] = square_fit(*ls, *rs, ls->line.normal);
        c = corner;
        // Side 1 runs along line 1 (perpendicular to n), side 2 along n.
        s1 = Vec2(n.y(), -n.x());
        if (s1.dot(e1) < 0) s1 = -s1;
        s2 = e2.dot(n) >= 0 ? n : Vec2(-n);
      }
      // The corner must lie where the sides begin: within the end gap (plus one point spacing
      // of a sparse, grazing side) of each side's first point.
      const auto spacing = [](const LocalSide& side) {
        return (side.far - side.near).norm() / std::max(1, side.count - 1);
      };
      if ((c - ls->near).norm() > config.max_end_gap_mm + spacing(*ls) ||
          (c - rs->near).norm() > config.max_end_gap_mm + spacing(*rs))
        continue;
      len1 = s1.dot(ls->far - c);
      len2 = s2.dot(rs->far - c);
      if (len1 < config.min_side_mm || len2 < config.min_side_mm) continue;
    }
    k.position = c;
    k.side_rad = {std::atan2(s1.y(), s1.x()), std::atan2(s2.y(), s2.x())};
    k.side_length_mm = {len1, len2};
    k.left_segment = e.left;
    k.right_segment = e.right;
    k.jump_mm = e.jump_mm;
    k.crease_deg = e.crease_deg;
    out.push_back(k);
  }
}

std::vector<Corner> detect_corners(std::span<const Vec2> points, const ScanLineResult& segmentation,
                                   const CornerConfig& config) {
  std::vector<Corner> out;
  detect_corners(points, segmentation, config, out);
  return out;
}

}  // namespace depal::algo
