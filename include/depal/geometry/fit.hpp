#pragma once
// Least-squares fits shared by every algorithm: 2D lines, 3D lines, planes, rigid transforms.
// All fits are total least squares (orthogonal distances), units follow the input (mm).

#include <algorithm>
#include <cmath>
#include <optional>
#include <span>
#include <vector>

#include "depal/geometry/types.hpp"

namespace depal {

/// Infinite 2D line { p : normal . p = offset }, |normal| = 1, with a point on it and its
/// direction (direction = normal rotated by -90 deg, i.e. (n.y, -n.x)).
struct Line2 {
  Vec2 point = Vec2::Zero();       ///< centroid of the fitted points
  Vec2 direction = Vec2::UnitX();  ///< unit direction
  Vec2 normal = Vec2::UnitY();     ///< unit normal
  double offset = 0.0;             ///< normal . point
  double rms = 0.0;                ///< RMS orthogonal residual of the fit
  double signed_distance(const Vec2& p) const { return normal.dot(p) - offset; }
};

/// Orthogonal least-squares line through points (optionally weighted, weights >= 0).
/// Returns nullopt for fewer than 2 points or when all points coincide.
std::optional<Line2> fit_line2(std::span<const Vec2> points, std::span<const double> weights = {});

/// The principal axis of a 2D least-squares fit before normalisation: the line is
/// { centroid + t * axis }, direction = axis / |axis|.
struct LineAxis {
  Vec2 centroid = Vec2::Zero();
  Vec2 axis = Vec2::UnitX();  ///< unnormalised, oriented like Line2::direction (x >= 0)
  double lmax = 0.0;          ///< scatter along the line: sum of squared offsets along it
  double lmin = 0.0;          ///< sum of squared orthogonal residuals (>= 0 up to rounding)
  /// The principal axis of the centred 2x2 scatter (sxx, sxy, syy) about centroid c; nullopt
  /// when the scatter vanishes.
  static std::optional<LineAxis> of_scatter(const Vec2& c, double sxx, double sxy, double syy);
  /// The normalised line of the points of total weight wsum (> 0) this axis was fitted to.
  Line2 line(double wsum) const;
};

/// Running weighted sums for the same orthogonal least-squares line in one pass (points added
/// one by one, e.g. while filtering). Sums are taken about `ref` (pick a point near the data)
/// so that the centred scatter does not lose precision.
struct LineMoments {
  Vec2 ref = Vec2::Zero();
  double w = 0.0, sx = 0.0, sy = 0.0, sxx = 0.0, sxy = 0.0, syy = 0.0;
  void add(const Vec2& p, double weight = 1.0) {  // inline: called per point in hot loops
    const double dx = p.x() - ref.x(), dy = p.y() - ref.y();
    w += weight;
    sx += weight * dx;
    sy += weight * dy;
    sxx += weight * dx * dx;
    sxy += weight * dx * dy;
    syy += weight * dy * dy;
  }
  /// nullopt for no weight or when all points coincide.
  std::optional<Line2> line() const;
  /// What line() normalises: for tests of many points against a growing fit without its
  /// square roots. nullopt exactly when line() is.
  std::optional<LineAxis> axis() const;
};

// Inline: called per point in hot loops (corners' local side fits) and per segment fit.

/// In closed form without trigonometry and with one square root: the eigenvector of the largest
/// eigenvalue from the better conditioned of its two formulas, x >= 0.
inline std::optional<LineAxis> LineAxis::of_scatter(const Vec2& c, double sxx, double sxy,
                                                    double syy) {
  if (sxx + syy <= 1e-18) return std::nullopt;
  const double tr = sxx + syy;
  const double det = sxx * syy - sxy * sxy;
  const double disc = std::sqrt(std::max(0.0, tr * tr - 4.0 * det));
  LineAxis a;
  a.centroid = c;
  a.lmax = 0.5 * (tr + disc);
  a.lmin = 0.5 * (tr - disc);
  const Vec2 v1(a.lmax - syy, sxy), v2(sxy, a.lmax - sxx);
  a.axis = v1.squaredNorm() >= v2.squaredNorm() ? v1 : v2;
  if (a.axis.squaredNorm() <= 1e-300) a.axis = sxx >= syy ? Vec2::UnitX() : Vec2::UnitY();
  if (a.axis.x() < 0.0 || (a.axis.x() == 0.0 && a.axis.y() < 0.0)) a.axis = -a.axis;
  return a;
}

inline std::optional<LineAxis> LineMoments::axis() const {
  if (w <= 0.0) return std::nullopt;
  const double mx = sx / w, my = sy / w;
  const double cxx = sxx - w * mx * mx, cxy = sxy - w * mx * my, cyy = syy - w * my * my;
  // Coincident points: the centred scatter is only rounding noise of the raw sums.
  if (cxx + cyy <= 1e-12 * (sxx + syy)) return std::nullopt;
  return LineAxis::of_scatter(ref + Vec2(mx, my), cxx, cxy, cyy);
}

/// The line of an axis fitted to points of total weight wsum, direction.x >= 0.
inline Line2 LineAxis::line(double wsum) const {
  Vec2 d = axis.normalized();
  if (d.x() < 0.0 || (d.x() == 0.0 && d.y() < 0.0)) d = -d;  // x underflowed to 0
  Line2 l;
  l.point = centroid;
  l.direction = d;
  l.normal = Vec2(-d.y(), d.x());
  l.offset = l.normal.dot(centroid);
  // Smallest eigenvalue of the scatter matrix = sum of squared orthogonal residuals.
  l.rms = std::sqrt(std::max(0.0, lmin) / wsum);
  return l;
}

inline std::optional<Line2> LineMoments::line() const {
  const auto a = axis();
  if (!a) return std::nullopt;
  return a->line(w);
}

/// Intersection of two infinite lines; nullopt when they are parallel within 1e-9 rad.
std::optional<Vec2> intersect(const Line2& a, const Line2& b);

/// Infinite 3D line through point with unit direction.
struct Line3 {
  Vec3 point = Vec3::Zero();
  Vec3 direction = Vec3::UnitX();
  double rms = 0.0;  ///< RMS orthogonal residual of the fit
  double distance(const Vec3& p) const { return (p - point).cross(direction).norm(); }
};

/// Orthogonal least-squares 3D line; nullopt for fewer than 2 distinct points.
std::optional<Line3> fit_line3(std::span<const Vec3> points);

/// Closest points between two 3D lines (s on a, t on b); nullopt when parallel.
struct ClosestPoints {
  Vec3 on_a, on_b;
  double distance;
};
std::optional<ClosestPoints> closest_points(const Line3& a, const Line3& b);

/// Plane { p : normal . p = offset }, |normal| = 1.
struct Plane {
  Vec3 normal = Vec3::UnitZ();
  double offset = 0.0;
  Vec3 centroid = Vec3::Zero();
  double rms = 0.0;  ///< RMS orthogonal residual
  double signed_distance(const Vec3& p) const { return normal.dot(p) - offset; }
};

/// Orthogonal least-squares plane; nullopt for fewer than 3 points or collinear points.
std::optional<Plane> fit_plane(std::span<const Vec3> points);
/// The same as fit_plane of the points points[indices[0]], points[indices[1]], ... (the same
/// arithmetic in the same order) without gathering them.
std::optional<Plane> fit_plane(std::span<const Vec3> points, std::span<const int> indices);

/// Asks for the point at p to be brought into the cache (a hint, for reads scattered over a large
/// image; a point may straddle two cache lines).
inline void prefetch_point(const Vec3* p) {
  __builtin_prefetch(p);
  __builtin_prefetch(reinterpret_cast<const char*>(p + 1) - 1);
}

/// Closed-form absolute orientation (SVD with the reflection fix): the rigid T minimising
/// sum |T * from_i - to_i|^2. Requires >= 3 non-collinear pairs (nullopt otherwise).
std::optional<Iso3> fit_rigid_transform(std::span<const Vec3> from, std::span<const Vec3> to);

}  // namespace depal
