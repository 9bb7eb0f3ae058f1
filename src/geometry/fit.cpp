#include "depal/geometry/fit.hpp"

#include <Eigen/Eigenvalues>
#include <Eigen/SVD>
#include <cmath>

namespace depal {

namespace {

std::optional<Line2> line_from_scatter(const Vec2& c, double sxx, double sxy, double syy,
                                       double wsum) {
  const auto a = LineAxis::of_scatter(c, sxx, sxy, syy);
  if (!a) return std::nullopt;
  return a->line(wsum);
}

/// Scatter matrix of the points about c: the six distinct sums of the symmetric matrix (the same
/// sums, in the same order, as accumulating the full outer products). `at(k)` is the k-th of the
/// n points.
template <class At>
Mat3 scatter_about(size_t n, const At& at, const Vec3& c) {
  double xx = 0, xy = 0, xz = 0, yy = 0, yz = 0, zz = 0;
  for (size_t k = 0; k < n; ++k) {
    const Vec3& p = at(k);
    const double x = p.x() - c.x(), y = p.y() - c.y(), z = p.z() - c.z();
    xx += x * x;
    xy += x * y;
    xz += x * z;
    yy += y * y;
    yz += y * z;
    zz += z * z;
  }
  Mat3 S;
  S << xx, xy, xz, xy, yy, yz, xz, yz, zz;
  return S;
}

template <class At>
Vec3 mean_of(size_t n, const At& at) {
  Vec3 c = Vec3::Zero();
  for (size_t k = 0; k < n; ++k) c += at(k);
  c /= static_cast<double>(n);
  return c;
}

template <class At>
std::optional<Plane> plane_of(size_t n, const At& at) {
  if (n < 3) return std::nullopt;
  const Vec3 c = mean_of(n, at);
  Eigen::SelfAdjointEigenSolver<Mat3> es(scatter_about(n, at, c));
  // Collinear (or coincident) points: the second eigenvalue vanishes too.
  if (es.eigenvalues()(1) <= 1e-12 * std::max(1.0, es.eigenvalues()(2))) return std::nullopt;
  Plane plane;
  plane.normal = es.eigenvectors().col(0).normalized();
  plane.centroid = c;
  plane.offset = plane.normal.dot(c);
  plane.rms = std::sqrt(std::max(0.0, es.eigenvalues()(0)) / static_cast<double>(n));
  return plane;
}

}  // namespace

std::optional<Line2> fit_line2(std::span<const Vec2> points, std::span<const double> weights) {
  if (points.size() < 2) return std::nullopt;
  const bool weighted = !weights.empty();
  double wsum = 0.0;
  Vec2 c = Vec2::Zero();
  for (size_t i = 0; i < points.size(); ++i) {
    const double w = weighted ? weights[i] : 1.0;
    c += w * points[i];
    wsum += w;
  }
  if (wsum <= 0.0) return std::nullopt;
  c /= wsum;
  double sxx = 0.0, sxy = 0.0, syy = 0.0;
  for (size_t i = 0; i < points.size(); ++i) {
    const double w = weighted ? weights[i] : 1.0;
    const Vec2 d = points[i] - c;
    sxx += w * d.x() * d.x();
    sxy += w * d.x() * d.y();
    syy += w * d.y() * d.y();
  }
  return line_from_scatter(c, sxx, sxy, syy, wsum);
}

std::optional<Vec2> intersect(const Line2& a, const Line2& b) {
  Mat2 A;
  A << a.normal.transpose(), b.normal.transpose();
  const double det = A.determinant();
  if (std::abs(det) < 1e-9) return std::nullopt;
  return A.inverse() * Vec2(a.offset, b.offset);
}

std::optional<Line3> fit_line3(std::span<const Vec3> points) {
  if (points.size() < 2) return std::nullopt;
  const auto at = [&](size_t k) -> const Vec3& { return points[k]; };
  const Vec3 c = mean_of(points.size(), at);
  const Mat3 S = scatter_about(points.size(), at, c);
  if (S.trace() <= 1e-18) return std::nullopt;
  Eigen::SelfAdjointEigenSolver<Mat3> es(S);
  Line3 line;
  line.point = c;
  line.direction = es.eigenvectors().col(2).normalized();
  line.rms = std::sqrt(std::max(0.0, es.eigenvalues()(0) + es.eigenvalues()(1)) /
                       static_cast<double>(points.size()));
  return line;
}

std::optional<ClosestPoints> closest_points(const Line3& a, const Line3& b) {
  const Vec3 w0 = a.point - b.point;
  const double aa = a.direction.dot(a.direction), bb = b.direction.dot(b.direction);
  const double ab = a.direction.dot(b.direction);
  const double d = a.direction.dot(w0), e = b.direction.dot(w0);
  const double den = aa * bb - ab * ab;
  if (den < 1e-12) return std::nullopt;
  const double s = (ab * e - bb * d) / den;
  const double t = (aa * e - ab * d) / den;
  ClosestPoints cp;
  cp.on_a = a.point + s * a.direction;
  cp.on_b = b.point + t * b.direction;
  cp.distance = (cp.on_a - cp.on_b).norm();
  return cp;
}

std::optional<Plane> fit_plane(std::span<const Vec3> points) {
  return plane_of(points.size(), [&](size_t k) -> const Vec3& { return points[k]; });
}

std::optional<Plane> fit_plane(std::span<const Vec3> points, std::span<const int> indices) {
  // The indices may scatter over a large image (a cache miss each): the points a few indices
  // ahead are prefetched.
  constexpr size_t kAhead = 16;
  return plane_of(indices.size(), [&](size_t k) -> const Vec3& {
    if (k + kAhead < indices.size()) prefetch_point(points.data() + indices[k + kAhead]);
    return points[static_cast<size_t>(indices[k])];
  });
}

std::optional<Iso3> fit_rigid_transform(std::span<const Vec3> from, std::span<const Vec3> to) {
  if (from.size() != to.size() || from.size() < 3) return std::nullopt;
  const double n = static_cast<double>(from.size());
  Vec3 cf = Vec3::Zero(), ct = Vec3::Zero();
  for (size_t i = 0; i < from.size(); ++i) {
    cf += from[i];
    ct += to[i];
  }
  cf /= n;
  ct /= n;
  Mat3 H = Mat3::Zero();
  Mat3 Sf = Mat3::Zero();
  for (size_t i = 0; i < from.size(); ++i) {
    H += (from[i] - cf) * (to[i] - ct).transpose();
    Sf += (from[i] - cf) * (from[i] - cf).transpose();
  }
  Eigen::SelfAdjointEigenSolver<Mat3> es(Sf);
  if (es.eigenvalues()(1) <= 1e-9 * std::max(1.0, es.eigenvalues()(2))) return std::nullopt;
  Eigen::JacobiSVD<Mat3> svd(H, Eigen::ComputeFullU | Eigen::ComputeFullV);
  const Mat3 U = svd.matrixU(), V = svd.matrixV();
  Mat3 D = Mat3::Identity();
  // Reflection fix (Arun/Umeyama): force det(R) = +1.
  if ((V * U.transpose()).determinant() < 0.0) D(2, 2) = -1.0;
  Iso3 T = Iso3::Identity();
  T.linear() = V * D * U.transpose();
  T.translation() = ct - T.linear() * cf;
  return T;
}

}  // namespace depal
