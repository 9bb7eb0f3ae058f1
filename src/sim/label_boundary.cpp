#include "depal/sim/label_boundary.hpp"

#include <cmath>
#include <stdexcept>

namespace depal::sim {

int mosd_class(std::uint32_t label) {
  if (label == 0) return -1;
  if (label < 10) return 0;
  return static_cast<int>(label / 10);
}

namespace {

void check(const OrganizedCloud& cloud, const Vec2& pixel, double radius_px) {
  if (cloud.label.size() != static_cast<size_t>(cloud.width) * static_cast<size_t>(cloud.height))
    throw std::invalid_argument("label boundary: the cloud has no label per pixel");
  if (!(radius_px >= 0.0) || !pixel.allFinite())
    throw std::invalid_argument("label boundary: need a finite pixel and radius >= 0");
}

// Calls f(x, y, class) for every labelled pixel in the disc until f returns true.
template <typename F>
bool any_in_disc(const OrganizedCloud& cloud, const Vec2& pixel, double radius_px, F&& f) {
  const int r = static_cast<int>(std::ceil(radius_px));
  const int x0 = static_cast<int>(std::lround(pixel.x())),
            y0 = static_cast<int>(std::lround(pixel.y()));
  for (int y = y0 - r; y <= y0 + r; ++y) {
    for (int x = x0 - r; x <= x0 + r; ++x) {
      if (x < 0 || y < 0 || x >= cloud.width || y >= cloud.height) continue;
      if (Vec2(x - pixel.x(), y - pixel.y()).squaredNorm() > radius_px * radius_px) continue;
      const int k = mosd_class(cloud.label[static_cast<size_t>(y * cloud.width + x)]);
      if (k >= 0 && f(x, y, k)) return true;
    }
  }
  return false;
}

// Object pixel (x, y) of class k: its row continues toward `step` (+-1) with 1..max_run pixels
// without a point, then a pixel of another class that lies farther from the camera.
bool shadow_edge(const OrganizedCloud& cloud, int x, int y, int k, int step, int max_run) {
  const Vec3& p = cloud.at(y, x);
  if (!OrganizedCloud::valid(p)) return false;
  const auto cls = [&](int xx) {
    return mosd_class(cloud.label[static_cast<size_t>(y * cloud.width + xx)]);
  };
  int xx = x + step, run = 0;
  while (xx >= 0 && xx < cloud.width && run <= max_run && cls(xx) < 0) xx += step, ++run;
  if (run == 0 || run > max_run || xx < 0 || xx >= cloud.width) return false;
  const int j = cls(xx);
  const Vec3& q = cloud.at(y, xx);
  return j != k && OrganizedCloud::valid(q) && q.squaredNorm() > p.squaredNorm();
}

}  // namespace

bool near_label_boundary(const OrganizedCloud& cloud, const Vec2& pixel, double radius_px) {
  check(cloud, pixel, radius_px);
  // Two different classes in the disc (the table is one class, so one of them is an object).
  int first = -1;
  return any_in_disc(cloud, pixel, radius_px, [&](int, int, int k) {
    if (first >= 0 && k != first) return true;
    first = k;
    return false;
  });
}

bool near_shadowed_label_boundary(const OrganizedCloud& cloud, const Vec2& pixel, double radius_px,
                                  int max_shadow_px) {
  if (max_shadow_px < 0) throw std::invalid_argument("label boundary: need max_shadow_px >= 0");
  if (near_label_boundary(cloud, pixel, radius_px)) return true;
  return any_in_disc(cloud, pixel, radius_px, [&](int x, int y, int k) {
    return k >= 1 && (shadow_edge(cloud, x, y, k, -1, max_shadow_px) ||
                      shadow_edge(cloud, x, y, k, +1, max_shadow_px));
  });
}

LabelBoundaryScore score_vertices_on_labels(const OrganizedCloud& cloud,
                                            std::span<const algo::SceneVertex> vertices,
                                            double radius_px, int max_shadow_px) {
  LabelBoundaryScore s;
  for (const algo::SceneVertex& v : vertices) {
    ++s.vertices;
    if (near_label_boundary(cloud, v.pixel, radius_px)) {
      ++s.near;
      ++s.near_shadowed;
    } else if (near_shadowed_label_boundary(cloud, v.pixel, radius_px, max_shadow_px)) {
      ++s.near_shadowed;
    } else {
      // No boundary in the disc: its labelled pixels are of one class; an object's, or not.
      int k = -1;
      any_in_disc(cloud, v.pixel, radius_px, [&](int, int, int c) { return k = c, true; });
      if (k >= 1) ++s.inside_object;
    }
  }
  return s;
}

}  // namespace depal::sim
