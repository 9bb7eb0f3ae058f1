#include "depal/interfaces/scan2d_svg.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>

namespace depal::io {

namespace {

/// Appends printf-formatted text.
template <typename... Args>
void add(std::string& out, const char* fmt, Args... args) {
  char buf[512];
  const int n = std::snprintf(buf, sizeof buf, fmt, args...);
  if (n > 0) out.append(buf, static_cast<size_t>(std::min<int>(n, sizeof buf - 1)));
}

}  // namespace

std::string scan2d_svg(const PolarScan& scan, const algo::LayerScanResult& r,
                       const std::vector<algo::GraspPlan>* grasps) {
  Vec2 lo = Vec2::Zero(), hi = Vec2::Zero();  // the sensor is always in the picture
  for (const auto& p : r.points_sensor) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  const double margin = 0.05 * std::max(100.0, (hi - lo).maxCoeff());
  lo -= Vec2::Constant(margin);
  hi += Vec2::Constant(margin);
  const double w = hi.x() - lo.x(), h = hi.y() - lo.y();
  const double stroke = std::max(w, h) / 600.0;
  // SVG y grows downward: draw (x, -y).
  std::string out;
  add(out,
      "<svg xmlns=\"http://www.w3.org/2000/svg\" viewBox=\"%.1f %.1f %.1f %.1f\" width=\"900\" "
      "height=\"%.0f\">\n",
      lo.x(), -hi.y(), w, h, 900.0 * h / w);
  add(out, "<rect x=\"%.1f\" y=\"%.1f\" width=\"%.1f\" height=\"%.1f\" fill=\"white\"/>\n", lo.x(),
      -hi.y(), w, h);
  add(out, "<title>scan2d: %zu beams, %zu valid, %zu segments, %zu corners (mm)</title>\n",
      scan.beams.size(), r.points_sensor.size(), r.segmentation.segments.size(), r.corners.size());
  add(out, "<g stroke=\"#cccccc\" stroke-width=\"%.2f\">\n", 0.3 * stroke);
  for (size_t i = 0; i < r.points_sensor.size(); i += 8)  // every 8th beam as a ray
    add(out, "<line x1=\"0\" y1=\"0\" x2=\"%.1f\" y2=\"%.1f\"/>\n", r.points_sensor[i].x(),
        -r.points_sensor[i].y());
  out += "</g>\n<g fill=\"#555555\">\n";
  for (const auto& p : r.points_sensor)
    add(out, "<circle cx=\"%.1f\" cy=\"%.1f\" r=\"%.2f\"/>\n", p.x(), -p.y(), 1.2 * stroke);
  add(out, "</g>\n<g stroke=\"#1f77b4\" stroke-width=\"%.2f\">\n", 2.0 * stroke);
  for (const auto& s : r.segmentation.segments)
    add(out, "<line x1=\"%.1f\" y1=\"%.1f\" x2=\"%.1f\" y2=\"%.1f\"/>\n", s.start.x(), -s.start.y(),
        s.end.x(), -s.end.y());
  add(out, "</g>\n<g stroke=\"#d62728\" stroke-width=\"%.2f\" fill=\"none\">\n", 1.5 * stroke);
  for (const auto& c : r.corners) {
    for (double a : c.side_rad)
      add(out, "<line x1=\"%.1f\" y1=\"%.1f\" x2=\"%.1f\" y2=\"%.1f\"/>\n", c.position.x(),
          -c.position.y(), c.position.x() + 60.0 * std::cos(a), -(c.position.y() + 60.0 * std::sin(a)));
    add(out, "<circle cx=\"%.1f\" cy=\"%.1f\" r=\"%.1f\"/>\n", c.position.x(), -c.position.y(),
        5.0 * stroke);
  }
  out += "</g>\n";
  if (grasps) {
    for (const auto& g : *grasps) {
      const bool a_known = g.known_case && *g.known_case == algo::GraspCase::kA;
      const bool b_known = g.known_case && *g.known_case == algo::GraspCase::kB;
      add(out, "<circle cx=\"%.1f\" cy=\"%.1f\" r=\"%.1f\" fill=\"%s\"><title>grasp case A</title></circle>\n",
          g.grasp_a_sensor.x(), -g.grasp_a_sensor.y(), 5.0 * stroke, a_known ? "#2ca02c" : "#98df8a");
      add(out, "<circle cx=\"%.1f\" cy=\"%.1f\" r=\"%.1f\" fill=\"%s\"><title>grasp case B</title></circle>\n",
          g.grasp_b_sensor.x(), -g.grasp_b_sensor.y(), 5.0 * stroke, b_known ? "#2ca02c" : "#98df8a");
      if (!g.known_case)
        add(out, "<rect x=\"%.1f\" y=\"%.1f\" width=\"%.1f\" height=\"%.1f\" fill=\"#ff7f0e\"><title>vacuum test</title></rect>\n",
            g.test_sensor.x() - 4.0 * stroke, -g.test_sensor.y() - 4.0 * stroke, 8.0 * stroke, 8.0 * stroke);
    }
  }
  add(out, "<polygon points=\"0,0 %.1f,%.1f %.1f,%.1f\" fill=\"black\"><title>sensor</title></polygon>\n",
      -8.0 * stroke, -4.0 * stroke, -8.0 * stroke, 4.0 * stroke);
  out += "</svg>\n";
  return out;
}

}  // namespace depal::io
