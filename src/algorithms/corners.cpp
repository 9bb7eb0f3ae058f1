#include "depal/algorithms/corners.hpp"

#include <algorithm>
#include <Eigen/Eigenvalues>
#include <cmath>
#include <optional>

namespace depal::algo {

namespace {

/// Unit direction of `line` oriented from `corner` toward `far_end`.
Vec2 side_direction(const Line2& line, const Vec2& corner, const Vec2& far_end) {
  return line.direction.dot(far_end - corner) >= 0.0 ? line.direction : Vec2(-line.direction);
}

/// |cos| of the angle between a segment's normal and the beam to its centroid (sensor at 0).
double incidence_cos(const ScanLineSegment& s) {
  return std::abs(s.line.normal.dot(s.line.point.normalized()));
}

/// Inliers of a segment: its points within the robust trim distance of its line.
struct SideScatter {
  Vec2 mean = Vec2::Zero();
  Mat2 scatter = Mat2::Zero();
  int count = 0;
  double weight = 1.0;
};

SideScatter side_scatter(std::span<const Vec2> points, const ScanLineSegment& s, double trim) {
  SideScatter out;
  for (int i = s.first; i <= s.last; ++i) {
    const Vec2& p = points[static_cast<size_t>(i)];
    if (std::abs(s.line.signed_distance(p)) > trim) continue;
    out.mean += p;
    ++out.count;
  }
  if (out.count == 0) return out;
  out.mean /= out.count;
  for (int i = s.first; i <= s.last; ++i) {
    const Vec2& p = points[static_cast<size_t>(i)];
    if (std::abs(s.line.signed_distance(p)) > trim) continue;
    const Vec2 d = p - out.mean;
    out.scatter += d * d.transpose();
  }
  // The beam footprint biases ranges on a face seen at grazing incidence (the mean range over
  // the footprint lies behind the face), so such a side gets less say: cos^2 of the incidence.
  const double cos_inc = incidence_cos(s);
  out.weight = cos_inc * cos_inc;
  return out;
}

/// Joint least squares of two perpendicular lines n . p = c1 (side 1) and (R n) . p = c2
/// (side 2), R = rotation by +90 deg: minimise n^T (S1 + R^T S2 R) n, the smallest
/// eigenvector. Returns the corner (intersection) and n, or nullopt when degenerate.
std::optional<std::pair<Vec2, Vec2>> square_fit(const SideScatter& a, const SideScatter& b,
                                                const Vec2& n_guess) {
  if (a.count < 2 || b.count < 2) return std::nullopt;
  Mat2 R;
  R << 0, -1, 1, 0;
  const Mat2 M = a.weight * a.scatter + b.weight * R.transpose() * b.scatter * R;
  Eigen::SelfAdjointEigenSolver<Mat2> es(M);
  Vec2 n = es.eigenvectors().col(0);
  if (n.dot(n_guess) < 0) n = -n;
  const Vec2 m = R * n;
  const double c1 = n.dot(a.mean), c2 = m.dot(b.mean);
  // n and m are orthonormal: the point with n.p = c1 and m.p = c2.
  return std::make_pair(Vec2(c1 * n + c2 * m), n);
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
      if ((c - l.end).norm() > config.max_end_gap_mm || (c - r.start).norm() > config.max_end_gap_mm)
        continue;
    }
    // Scan order: the left segment ends and the right one starts at the corner.
    const Vec2 far_l = l.start, far_r = r.end;
    // Convex: each far end lies behind the other side's (sensor-facing) line.
    const double behind = 0.5 * config.min_side_mm;
    if (l.line.signed_distance(far_r) > -behind || r.line.signed_distance(far_l) > -behind) continue;
    const Vec2 d1 = side_direction(l.line, c, far_l), d2 = side_direction(r.line, c, far_r);
    const double len1 = d1.dot(far_l - c), len2 = d2.dot(far_r - c);
    if (len1 < config.min_side_mm || len2 < config.min_side_mm) continue;
    Corner k;
    k.magnitude_rad = std::acos(std::clamp(d1.dot(d2), -1.0, 1.0));
    Vec2 s1 = d1, s2 = d2;
    if (robust) {
      if (l.support < config.min_side_points || r.support < config.min_side_points) continue;
      const double min_cos = std::cos(deg2rad(config.max_incidence_deg));
      if (incidence_cos(l) < min_cos || incidence_cos(r) < min_cos) continue;
      if (config.square_fit) {
        const double trim = std::max(3.0 * seg.noise_sigma_mm, 1.0);
        const auto sq =
            square_fit(side_scatter(points, l, trim), side_scatter(points, r, trim), l.line.normal);
        if (!sq) continue;
        c = sq->first;
        const Vec2& n = sq->second;
        // Side 1 runs along line 1 (perpendicular to n), side 2 along n.
        s1 = Vec2(n.y(), -n.x());
        if (s1.dot(d1) < 0) s1 = -s1;
        s2 = s2.dot(n) >= 0 ? n : Vec2(-n);
      }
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
