#include "depal/sim/label_boundary.hpp"

#include <cmath>
#include <stdexcept>

namespace depal::sim {

int mosd_class(std::uint32_t label) {
  if (label == 0) return -1;
  if (label < 10) return 0;
  return static_cast<int>(label / 10);
}

bool near_label_boundary(const OrganizedCloud& cloud, const Vec2& pixel, double radius_px) {
  if (cloud.label.size() != static_cast<size_t>(cloud.width) * static_cast<size_t>(cloud.height))
    throw std::invalid_argument("label boundary: the cloud has no label per pixel");
  if (!(radius_px >= 0.0) || !pixel.allFinite())
    throw std::invalid_argument("label boundary: need a finite pixel and radius >= 0");
  const int r = static_cast<int>(std::ceil(radius_px));
  const int x0 = static_cast<int>(std::lround(pixel.x())),
            y0 = static_cast<int>(std::lround(pixel.y()));
  // Two different classes in the disc (the table is one class, so one of them is an object).
  int first = -1;
  for (int y = y0 - r; y <= y0 + r; ++y) {
    for (int x = x0 - r; x <= x0 + r; ++x) {
      if (x < 0 || y < 0 || x >= cloud.width || y >= cloud.height) continue;
      if (Vec2(x - pixel.x(), y - pixel.y()).squaredNorm() > radius_px * radius_px) continue;
      const int k = mosd_class(cloud.label[static_cast<size_t>(y * cloud.width + x)]);
      if (k < 0) continue;
      if (first >= 0 && k != first) return true;
      first = k;
    }
  }
  return false;
}

LabelBoundaryScore score_vertices_on_labels(const OrganizedCloud& cloud,
                                            std::span<const algo::SceneVertex> vertices,
                                            double radius_px) {
  LabelBoundaryScore s;
  for (const algo::SceneVertex& v : vertices) {
    ++s.vertices;
    if (near_label_boundary(cloud, v.pixel, radius_px)) ++s.near;
  }
  return s;
}

}  // namespace depal::sim
