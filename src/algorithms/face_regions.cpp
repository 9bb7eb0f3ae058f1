#include "depal/algorithms/face_regions.hpp"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <future>
#include <iterator>
#include <stdexcept>
#include <utility>

#include "depal/algorithms/split_rows.hpp"

namespace depal::algo {

namespace {

constexpr std::uint8_t kJoinsRight = 1, kJoinsDown = 2;  // link bits of a pixel

double cross2(const Vec2& o, const Vec2& a, const Vec2& b) {
  return (a - o).x() * (b - o).y() - (a - o).y() * (b - o).x();
}

// Drops the points that lie well inside the octagon of the extreme points in 8 directions
// (Akl-Toussaint): they are no hull vertices, and a large region's hull then sorts its boundary
// points only. "Well inside" (1 um from every side) keeps every point that rounding could put
// on the hull, so the hull is the one of all points.
void drop_interior(std::vector<Vec2>& pts) {
  constexpr double kMarginMm = 1e-3;
  // Support directions counter-clockwise from -y: their extreme points go round the hull.
  const Vec2 dirs[8] = {{0, -1}, {1, -1}, {1, 0}, {1, 1}, {0, 1}, {-1, 1}, {-1, 0}, {-1, -1}};
  if (pts.empty()) return;
  Vec2 ext[8];
  double best[8];
  for (int d = 0; d < 8; ++d) ext[d] = pts.front(), best[d] = dirs[d].dot(pts.front());
  for (const Vec2& p : pts)
    for (int d = 0; d < 8; ++d)
      if (const double s = dirs[d].dot(p); s > best[d]) best[d] = s, ext[d] = p;
  Vec2 from[8], edge[8];
  double min_cross[8];
  int sides = 0;
  for (int d = 0; d < 8; ++d) {
    const Vec2 e = ext[(d + 1) % 8] - ext[d];
    if (e.norm() < kMarginMm) continue;  // repeated extreme point
    from[sides] = ext[d], edge[sides] = e, min_cross[sides] = kMarginMm * e.norm();
    ++sides;
  }
  if (sides < 3) return;
  std::erase_if(pts, [&](const Vec2& p) {
    for (int i = 0; i < sides; ++i) {
      const Vec2 q = p - from[i];
      if (edge[i].x() * q.y() - edge[i].y() * q.x() <= min_cross[i]) return false;
    }
    return true;
  });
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

// Plane, outliers dropped, rectangle: nullopt when the region is not an upward planar face.
std::optional<FaceRegion> measure_region(const OrganizedCloud& cloud, const std::vector<int>& pix,
                                         const FaceRegionConfig& config, std::vector<Vec3>& pts,
                                         std::vector<Vec3>& all) {
  // The region's pixels come in growing order, scattered over the image (a cache miss each):
  // their points are prefetched a few pixels ahead.
  constexpr size_t kAhead = 16;
  all.resize(pix.size());
  const Vec3* const points = cloud.points_mm.data();
  for (size_t k = 0; k < pix.size(); ++k) {
    if (k + kAhead < pix.size()) {
      const Vec3* ahead = points + pix[k + kAhead];
      __builtin_prefetch(ahead);
      __builtin_prefetch(reinterpret_cast<const char*>(ahead + 1) -
                         1);  // a point may span two lines
    }
    all[k] = points[pix[k]];
  }
  auto plane = fit_plane(all);
  if (!plane) return std::nullopt;
  const double lim = std::max(config.outlier_floor_mm, config.outlier_rms * plane->rms);
  pts.clear();
  std::copy_if(all.begin(), all.end(), std::back_inserter(pts),
               [&](const Vec3& p) { return !(std::abs(plane->signed_distance(p)) > lim); });
  plane = fit_plane(pts);
  if (!plane || static_cast<int>(pts.size()) < config.min_pixels) return std::nullopt;
  if (plane->normal.z() < 0.0) plane->normal = -plane->normal, plane->offset = -plane->offset;
  if (plane->normal.z() < std::cos(deg2rad(config.max_tilt_deg)) ||
      plane->rms > config.max_plane_rms_mm)
    return std::nullopt;
  const Vec3 n = plane->normal;
  const Vec3 e1 = (Vec3::UnitX() - n.x() * n).normalized(), e2 = n.cross(e1);
  std::vector<Vec2> flat;
  flat.reserve(pts.size());
  for (const Vec3& p : pts)
    flat.emplace_back(e1.dot(p - plane->centroid), e2.dot(p - plane->centroid));
  drop_interior(flat);
  const Rect r = min_area_rect(convex_hull(flat));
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
  size_t nearest = 0;
  for (size_t k = 0; k < all.size(); ++k) {
    const double d = (all[k] - f.centre).squaredNorm();
    if (d < best) best = d, nearest = k;
  }
  const int p = pix[nearest];
  f.seed_pixel = Vec2(p % cloud.width, p / cloud.width);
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
  // Which open (valid, non-edge) 4-neighbours join (heights within max_step_mm), computed once
  // per pair in one pass over the image (its two halves of the rows on two threads): the grower
  // then reads bytes, not points scattered over the image.
  std::vector<char> open(cloud.points_mm.size());
  std::vector<std::uint8_t> link(open.size(), 0);
  const auto is_open = [&](int i) {
    return !edges.flags[static_cast<size_t>(i)] && OrganizedCloud::valid(pts3[i]);
  };
  const auto joins = [&](int a, int b) {
    return is_open(b) && !(std::abs(pts3[b].z() - pts3[a].z()) > config.max_step_mm);
  };
  const bool split = split_worthwhile(config.parallel, n);
  split_rows(h, split, [&](int r0, int r1, int) {
    for (int r = r0; r < r1; ++r)
      for (int c = 0; c < w; ++c) {
        const int i = r * w + c;
        open[static_cast<size_t>(i)] = is_open(i) ? 1 : 0;
        if (!open[static_cast<size_t>(i)]) continue;
        link[static_cast<size_t>(i)] =
            static_cast<std::uint8_t>((c + 1 < w && joins(i, i + 1) ? kJoinsRight : 0) |
                                      (r + 1 < h && joins(i, i + w) ? kJoinsDown : 0));
      }
  });
  // The regions of at least min_pixels, in the order they are found.
  std::vector<std::vector<int>> grown;
  std::vector<int> region, stack;
  for (int start = 0; start < n; ++start) {
    if (!open[static_cast<size_t>(start)]) continue;
    open[static_cast<size_t>(start)] = 0;
    region.clear();
    stack.assign(1, start);
    while (!stack.empty()) {
      const int p = stack.back();
      stack.pop_back();
      region.push_back(p);
      // Left, right, up, down (the link bits of the pixel at the end of the row never join).
      const bool join[4] = {p > 0 && (link[static_cast<size_t>(p - 1)] & kJoinsRight),
                            (link[static_cast<size_t>(p)] & kJoinsRight) != 0,
                            p >= w && (link[static_cast<size_t>(p - w)] & kJoinsDown),
                            (link[static_cast<size_t>(p)] & kJoinsDown) != 0};
      const int nbr[4] = {p - 1, p + 1, p - w, p + w};
      for (int k = 0; k < 4; ++k) {
        if (!join[k] || !open[static_cast<size_t>(nbr[k])]) continue;
        open[static_cast<size_t>(nbr[k])] = 0;
        stack.push_back(nbr[k]);
      }
    }
    if (static_cast<int>(region.size()) >= config.min_pixels) grown.push_back(std::move(region));
  }
  out.components = static_cast<int>(grown.size());
  // Each region is measured on its own (from the read-only cloud): two threads take the regions
  // one at a time, the results keep the regions' order.
  std::vector<std::optional<FaceRegion>> measured(grown.size());
  std::atomic<size_t> next{0};
  const auto measure_some = [&] {
    std::vector<Vec3> pts, all;
    for (size_t k; (k = next.fetch_add(1)) < grown.size();)
      measured[k] = measure_region(cloud, grown[k], config, pts, all);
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
