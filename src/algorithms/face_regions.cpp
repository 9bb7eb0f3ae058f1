#include "depal/algorithms/face_regions.hpp"

#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <future>
#include <limits>
#include <memory>
#include <span>
#include <stdexcept>
#include <utility>

#include "depal/algorithms/split_rows.hpp"

namespace depal::algo {

namespace {

constexpr std::uint8_t kJoinsRight = 1, kJoinsDown = 2, kOpen = 4;  // link bits of a pixel

double cross2(const Vec2& o, const Vec2& a, const Vec2& b) {
  return (a - o).x() * (b - o).y() - (a - o).y() * (b - o).x();
}

// The region's points on its plane (2D, about the plane's centroid) that may be hull vertices:
// those not well inside the octagon of the extreme points in 8 directions (Akl-Toussaint; a
// large region's hull then sorts its boundary points only). "Well inside" (1 um from every side)
// keeps every point that rounding could put on the hull, so the hull is the one of all points.
// The kept points keep their order.
void hull_candidates(std::span<const Vec2> pts, std::vector<Vec2>& out) {
  constexpr double kMarginMm = 1e-3;
  out.clear();
  if (pts.empty()) return;
  // Support values in the directions (0,-1), (1,-1), (1,0), (1,1), (0,1), (-1,1), (-1,0),
  // (-1,-1), counter-clockwise from -y (their extreme points go round the hull): each is exactly
  // the dot product with its direction (the products with 0 and +-1 are exact).
  const auto support = [](const Vec2& p, double(&s)[8]) {
    const double x = p.x(), y = p.y(), sum = x + y, diff = x - y;
    s[0] = -y, s[1] = diff, s[2] = x, s[3] = sum, s[4] = y, s[5] = -diff, s[6] = -x, s[7] = -sum;
  };
  Vec2 ext[8];
  double best[8], s[8];
  support(pts.front(), best);
  for (Vec2& e : ext) e = pts.front();
  for (const Vec2& p : pts) {
    support(p, s);
    for (int d = 0; d < 8; ++d)
      if (s[d] > best[d]) best[d] = s[d], ext[d] = p;
  }
  // The octagon's sides, padded to 8 with sides that every point is inside (0 > -inf), so that
  // each point takes the same 8 tests.
  double from_x[8], from_y[8], edge_x[8], edge_y[8], min_cross[8];
  int sides = 0;
  for (int d = 0; d < 8; ++d) {
    const Vec2 e = ext[(d + 1) % 8] - ext[d];
    if (e.norm() < kMarginMm) continue;  // repeated extreme point
    from_x[sides] = ext[d].x(), from_y[sides] = ext[d].y();
    edge_x[sides] = e.x(), edge_y[sides] = e.y(), min_cross[sides] = kMarginMm * e.norm();
    ++sides;
  }
  if (sides < 3) {
    out.assign(pts.begin(), pts.end());
    return;
  }
  for (int i = sides; i < 8; ++i)
    from_x[i] = from_y[i] = edge_x[i] = edge_y[i] = 0.0,
    min_cross[i] = -std::numeric_limits<double>::infinity();
  // Side i's test value of (x, y) (inside: > min_cross[i]).
  const auto side_value = [&](int i, double x, double y) {
    const double qx = x - from_x[i], qy = y - from_y[i];
    return edge_x[i] * qy - edge_y[i] * qx;
  };
  const auto inside_all = [&](double x, double y, const double(&limit)[8]) {
    bool inside = true;
    for (int i = 0; i < 8; ++i) inside &= side_value(i, x, y) > limit[i];
    return inside;
  };
  // A box inside the octagon whose points all pass every side test, so that only the points
  // outside it are tested (the same points are kept): each test is linear in the point, so its
  // least value over the box is at a corner, and the corners pass with a margin of
  // 1e-12 R (|edge.x| + |edge.y|), over 1000 times the tests' rounding error (at most
  // ~6 * 2^-53 times that product; R bounds the coordinates' differences, as every point lies in
  // the box of the extreme points). The box is the extreme points' box scaled about their mean,
  // as far as its corners pass (bisection).
  const double x_lo = ext[6].x(), x_hi = ext[2].x(), y_lo = ext[0].y(), y_hi = ext[4].y();
  const double range = (x_hi - x_lo) + (y_hi - y_lo) + 1.0;
  double limit[8];
  for (int i = 0; i < 8; ++i)
    limit[i] = min_cross[i] + 1e-12 * range * (std::abs(edge_x[i]) + std::abs(edge_y[i]));
  Vec2 mid = Vec2::Zero();
  for (const Vec2& e : ext) mid += e / 8.0;
  const auto box = [&](double scale) {
    return std::array<double, 4>{
        mid.x() + scale * (x_lo - mid.x()), mid.x() + scale * (x_hi - mid.x()),
        mid.y() + scale * (y_lo - mid.y()), mid.y() + scale * (y_hi - mid.y())};
  };
  const auto corners_inside = [&](const std::array<double, 4>& b) {
    return inside_all(b[0], b[2], limit) && inside_all(b[1], b[2], limit) &&
           inside_all(b[0], b[3], limit) && inside_all(b[1], b[3], limit);
  };
  std::array<double, 4> inner{0.0, 0.0, 0.0, 0.0};  // x lo, x hi, y lo, y hi; empty: none
  if (corners_inside(box(0.0))) {
    double fits = 0.0, fails = 1.0;
    for (int k = 0; k < 30; ++k) {
      const double scale = 0.5 * (fits + fails);
      (corners_inside(box(scale)) ? fits : fails) = scale;
    }
    inner = box(fits);
  }
  for (const Vec2& p : pts) {
    const bool in_box =
        p.x() > inner[0] && p.x() < inner[1] && p.y() > inner[2] && p.y() < inner[3];
    if (!in_box && !inside_all(p.x(), p.y(), min_cross)) out.push_back(p);
  }
}

// Convex hull (counter-clockwise, Andrew's monotone chain); `pts` is sorted in place.
std::vector<Vec2> convex_hull(std::vector<Vec2>& pts) {
  std::sort(pts.begin(), pts.end(), [](const Vec2& a, const Vec2& b) {
    return a.x() < b.x() || (a.x() == b.x() && a.y() < b.y());
  });
  std::vector<Vec2> hull(2 * pts.size());
  size_t k = 0;
  for (size_t i = 0; i < pts.size(); ++i) {
    while (k >= 2 && cross2(hull[k - 2], hull[k - 1], pts[i]) <= 0.0) --k;
    hull[k++] = pts[i];
  }
  for (size_t i = pts.size() - 1, t = k + 1; i > 0; --i) {
    while (k >= t && cross2(hull[k - 2], hull[k - 1], pts[i - 1]) <= 0.0) --k;
    hull[k++] = pts[i - 1];
  }
  hull.resize(k > 1 ? k - 1 : k);
  return hull;
}

struct Rect {
  Vec2 centre, axis;  // axis: unit direction of the first side
  Vec2 size;
};

// Minimum-area rectangle around the hull: one of its sides lies along a hull edge.
Rect min_area_rect(const std::vector<Vec2>& hull) {
  Rect best{Vec2::Zero(), Vec2::UnitX(), Vec2::Zero()};
  double best_area = 1e300;
  for (size_t i = 0; i < hull.size(); ++i) {
    const Vec2 e = hull[(i + 1) % hull.size()] - hull[i];
    if (e.norm() < 1e-9) continue;
    const Vec2 a = e.normalized(), b(-a.y(), a.x());
    double lo_a = 1e300, hi_a = -1e300, lo_b = 1e300, hi_b = -1e300;
    for (const Vec2& p : hull) {
      lo_a = std::min(lo_a, a.dot(p)), hi_a = std::max(hi_a, a.dot(p));
      lo_b = std::min(lo_b, b.dot(p)), hi_b = std::max(hi_b, b.dot(p));
    }
    const double area = (hi_a - lo_a) * (hi_b - lo_b);
    if (area < best_area) {
      best_area = area;
      best.axis = a;
      best.size = Vec2(hi_a - lo_a, hi_b - lo_b);
      best.centre = 0.5 * (lo_a + hi_a) * a + 0.5 * (lo_b + hi_b) * b;
    }
  }
  return best;
}

// Per-thread buffers of the measurements (reused from region to region).
struct MeasureScratch {
  std::vector<int> kept;       // the region's pixels within the outlier limit of the first plane
  std::vector<Vec2> on_plane;  // the kept points on the plane (2D)
  std::vector<Vec2> flat;      // those that may be hull vertices
};

// Plane, outliers dropped, rectangle: nullopt when the region is not an upward planar face. The
// points are read where they lie in the cloud (`pix` in growing order), not gathered: a copy of
// the floor's ~160k points is 4 MB of fresh memory to fault in on every call.
std::optional<FaceRegion> measure_region(const OrganizedCloud& cloud, std::span<const int> pix,
                                         const FaceRegionConfig& config, MeasureScratch& s) {
  const std::span<const Vec3> points(cloud.points_mm);
  // The k-th point of the pixels `idx`, prefetching a few ahead (they scatter over the image).
  const auto point = [&](std::span<const int> idx, size_t k) -> const Vec3& {
    constexpr size_t kAhead = 16;
    if (k + kAhead < idx.size()) prefetch_point(points.data() + idx[k + kAhead]);
    return points[static_cast<size_t>(idx[k])];
  };
  auto plane = fit_plane(points, pix);
  if (!plane) return std::nullopt;
  const double lim = std::max(config.outlier_floor_mm, config.outlier_rms * plane->rms);
  s.kept.clear();
  for (size_t k = 0; k < pix.size(); ++k)
    if (!(std::abs(plane->signed_distance(point(pix, k))) > lim)) s.kept.push_back(pix[k]);
  plane = fit_plane(points, s.kept);
  if (!plane || static_cast<int>(s.kept.size()) < config.min_pixels) return std::nullopt;
  if (plane->normal.z() < 0.0) plane->normal = -plane->normal, plane->offset = -plane->offset;
  if (plane->normal.z() < std::cos(deg2rad(config.max_tilt_deg)) ||
      plane->rms > config.max_plane_rms_mm)
    return std::nullopt;
  const Vec3 n = plane->normal;
  const Vec3 e1 = (Vec3::UnitX() - n.x() * n).normalized(), e2 = n.cross(e1);
  const Vec3 c = plane->centroid;
  s.on_plane.resize(s.kept.size());
  for (size_t k = 0; k < s.kept.size(); ++k) {
    const Vec3 d = point(s.kept, k) - c;
    s.on_plane[k] = Vec2(e1.dot(d), e2.dot(d));
  }
  hull_candidates(s.on_plane, s.flat);
  const Rect r = min_area_rect(convex_hull(s.flat));
  FaceRegion f;
  f.pixels = static_cast<int>(pix.size());
  f.plane = *plane;
  f.centre = plane->centroid + r.centre.x() * e1 + r.centre.y() * e2;
  Vec2 a = r.axis, b(-r.axis.y(), r.axis.x());
  Vec2 size = r.size;
  if (size.x() < size.y()) std::swap(a, b), std::swap(size.x(), size.y());
  f.u = (a.x() * e1 + a.y() * e2).normalized();
  f.v = n.cross(f.u);
  f.size_mm = size;
  double best = 1e300;
  int nearest = pix.front();
  for (size_t k = 0; k < pix.size(); ++k) {
    const double d = (point(pix, k) - f.centre).squaredNorm();
    if (d < best) best = d, nearest = pix[k];
  }
  f.seed_pixel = Vec2(nearest % cloud.width, nearest / cloud.width);
  return f;
}

}  // namespace

FaceRegionResult find_face_regions(const OrganizedCloud& cloud, const EdgeMap& edges,
                                   const FaceRegionConfig& config) {
  if (!edges.matches(cloud))
    throw std::invalid_argument("face regions: edge map and cloud differ in size");
  const auto t0 = std::chrono::steady_clock::now();
  FaceRegionResult out;
  const int w = cloud.width, h = cloud.height, n = w * h;
  const Vec3* const pts3 = cloud.points_mm.data();
  // Per pixel: open (valid, not an edge pixel, not yet grown) and which open 4-neighbours join
  // (heights within max_step_mm), computed once per pair in one pass over the image (its two
  // halves of the rows on two threads): the grower then reads bytes, not points scattered over
  // the image. The loops keep what they read in locals: a byte store may alias anything, so a
  // value read through a reference would be reloaded after every store.
  std::vector<std::uint8_t> link(cloud.points_mm.size(), 0);
  const bool split = split_worthwhile(config.parallel, n);
  split_rows(h, split, [&](int r0, int r1, int) {
    std::uint8_t* const links = link.data();
    const std::uint8_t* const edge_flags = edges.flags.data();
    const Vec3* const pts = pts3;
    const int width = w, height = h;
    const double max_step = config.max_step_mm;
    const auto is_open = [=](int i) { return !edge_flags[i] && OrganizedCloud::valid(pts[i]); };
    // Open pixels of the row and of the next one.
    std::vector<std::uint8_t> open_buf(2 * static_cast<size_t>(width));
    std::uint8_t* open = open_buf.data();
    std::uint8_t* open_below = open + width;
    for (int c = 0; c < width && r0 < r1; ++c) open[c] = is_open(r0 * width + c);
    for (int r = r0; r < r1; ++r) {
      const bool below = r + 1 < height;
      for (int c = 0; c < width && below; ++c) open_below[c] = is_open((r + 1) * width + c);
      for (int c = 0; c < width; ++c) {
        if (!open[c]) continue;
        const int i = r * width + c;
        const double z = pts[i].z();
        const bool right =
            c + 1 < width && open[c + 1] && !(std::abs(pts[i + 1].z() - z) > max_step);
        const bool down = below && open_below[c] && !(std::abs(pts[i + width].z() - z) > max_step);
        links[i] =
            static_cast<std::uint8_t>(kOpen | (right ? kJoinsRight : 0) | (down ? kJoinsDown : 0));
      }
      std::swap(open, open_below);
    }
  });
  // The regions of at least min_pixels, in the order they are found: each one's pixels (in
  // growing order) are a span of `pixels`. A pixel is pushed at most once (it is closed when
  // pushed), so a stack of n entries never overflows.
  const auto pixels = std::make_unique_for_overwrite<int[]>(static_cast<size_t>(n));
  const auto stack = std::make_unique_for_overwrite<int[]>(static_cast<size_t>(n));
  std::vector<std::span<const int>> grown;
  {
    std::uint8_t* const links = link.data();
    int* const px = pixels.get();
    int* const stk = stack.get();
    const int width = w;
    const int min_pixels = config.min_pixels;
    constexpr auto kClosed = static_cast<std::uint8_t>(~kOpen);
    // Pushes pixel q when `joins` and q is still open.
    const auto push = [links, stk](bool joins, int q, int& top) {
      if (!joins || !(links[q] & kOpen)) return;
      links[q] &= kClosed;
      stk[top++] = q;
    };
    int used = 0;
    for (int start = 0; start < n; ++start) {
      if (!(links[start] & kOpen)) continue;
      links[start] &= kClosed;
      const int first = used;
      int top = 0;
      stk[top++] = start;
      while (top > 0) {
        const int p = stk[--top];
        px[used++] = p;
        // Left, right, up, down (the link bits of the pixel at the end of the row never join;
        // clearing kOpen leaves the join bits as they are).
        const std::uint8_t here = links[p];
        push(p > 0 && (links[p - 1] & kJoinsRight), p - 1, top);
        push((here & kJoinsRight) != 0, p + 1, top);
        push(p >= width && (links[p - width] & kJoinsDown), p - width, top);
        push((here & kJoinsDown) != 0, p + width, top);
      }
      if (used - first >= min_pixels)
        grown.emplace_back(px + first, static_cast<size_t>(used - first));
      else
        used = first;
    }
  }
  out.components = static_cast<int>(grown.size());
  // Each region is measured on its own (from the read-only cloud): two threads take the regions
  // one at a time, the results keep the regions' order.
  std::vector<std::optional<FaceRegion>> measured(grown.size());
  std::atomic<size_t> next{0};
  const auto measure_some = [&] {
    MeasureScratch scratch;
    for (size_t k; (k = next.fetch_add(1)) < grown.size();)
      measured[k] = measure_region(cloud, grown[k], config, scratch);
  };
  std::future<void> helper;
  if (split && grown.size() >= 2) helper = std::async(std::launch::async, measure_some);
  measure_some();
  if (helper.valid()) helper.get();
  for (auto& f : measured)
    if (f) out.regions.push_back(std::move(*f));
  out.time_us =
      std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t0).count();
  return out;
}

}  // namespace depal::algo
