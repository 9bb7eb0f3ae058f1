#include "depal/interfaces/run_report.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <sstream>

#include "depal/interfaces/json_fields.hpp"
#include "depal/interfaces/text.hpp"

namespace depal::io {

namespace {

nlohmann::json finite_or_null(double v) {
  return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr);
}

std::string html_escape(const std::string& s) {
  std::string out;
  for (const char c : s) {
    switch (c) {
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '&':
        out += "&amp;";
        break;
      case '"':
        out += "&quot;";
        break;
      default:
        out += c;
    }
  }
  return out;
}

std::string num(double v, int decimals = 1) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", decimals, v);
  return buf;
}

/// Convex hull (counter-clockwise) of the box's corners seen from above.
std::vector<Vec2> footprint(const OrientedBox& box) {
  std::vector<Vec2> p;
  for (const Vec3& c : box.corners_world()) p.emplace_back(c.x(), c.y());
  std::sort(p.begin(), p.end(), [](const Vec2& a, const Vec2& b) {
    return a.x() < b.x() || (a.x() == b.x() && a.y() < b.y());
  });
  const auto cross = [](const Vec2& o, const Vec2& a, const Vec2& b) {
    return (a.x() - o.x()) * (b.y() - o.y()) - (a.y() - o.y()) * (b.x() - o.x());
  };
  std::vector<Vec2> h(2 * p.size());
  size_t k = 0;
  for (size_t i = 0; i < p.size(); ++i) {
    while (k >= 2 && cross(h[k - 2], h[k - 1], p[i]) <= 0) --k;
    h[k++] = p[i];
  }
  for (size_t i = p.size() - 1, t = k + 1; i-- > 0;) {
    while (k >= t && cross(h[k - 2], h[k - 1], p[i]) <= 0) --k;
    h[k++] = p[i];
  }
  h.resize(k - 1);
  return h;
}

struct View {
  double scale, w, h;
  double X(double px) const { return w / 2 + scale * px; }
  double Y(double py) const { return h / 2 - scale * py; }  // pallet y up on the page
  std::string x(double px) const { return num(X(px)); }
  std::string y(double py) const { return num(Y(py)); }
};

/// Top view of the pallet: boxes present before the pick (shade = height), the picked box in
/// red, detections as blue dots, the grasp as a cross.
std::string top_view(const sim::Scene& scene, const std::vector<bool>& present,
                     const std::optional<int>& picked, const std::vector<Vec3>& detections,
                     const std::optional<Vec3>& grasp) {
  const Vec2 half = 0.5 * scene.pallet.size_mm;
  constexpr double kWidth = 320.0, kMargin = 100.0;  // px, mm around the pallet
  const double scale = kWidth / (2 * (half.x() + kMargin));
  const View v{scale, kWidth, 2 * (half.y() + kMargin) * scale};
  std::ostringstream s;
  s << "<svg xmlns='http://www.w3.org/2000/svg' width='" << num(v.w, 0) << "' height='"
    << num(v.h, 0) << "'><rect x='" << v.x(-half.x()) << "' y='" << v.y(half.y()) << "' width='"
    << num(2 * half.x() * v.scale) << "' height='" << num(2 * half.y() * v.scale)
    << "' fill='#d9c7a3' stroke='#8a7350'/>";
  double zmax = 1.0;
  for (const auto& b : scene.boxes) zmax = std::max(zmax, b.box.centre().z());
  std::vector<size_t> order;
  for (size_t i = 0; i < scene.boxes.size(); ++i)
    if (i < present.size() && present[i]) order.push_back(i);
  std::sort(order.begin(), order.end(), [&](size_t a, size_t b) {
    return scene.boxes[a].box.centre().z() < scene.boxes[b].box.centre().z();
  });
  for (const size_t i : order) {
    const double t = std::clamp(scene.boxes[i].box.centre().z() / zmax, 0.0, 1.0);
    const int shade = static_cast<int>(225 - 120 * t);
    const bool is_picked = picked && *picked == static_cast<int>(i);
    s << "<polygon points='";
    for (const Vec2& p : footprint(scene.boxes[i].box)) s << v.x(p.x()) << "," << v.y(p.y()) << " ";
    s << "' fill='"
      << (is_picked ? std::string("#e06060")
                    : "rgb(" + std::to_string(shade) + "," + std::to_string(shade) + "," +
                          std::to_string(shade) + ")")
      << "' stroke='#333' stroke-width='0.6'><title>box " << i << "</title></polygon>";
  }
  for (const Vec3& d : detections)
    s << "<circle cx='" << v.x(d.x()) << "' cy='" << v.y(d.y()) << "' r='3' fill='#2060d0'/>";
  if (grasp) {
    const double gx = v.X(grasp->x()), gy = v.Y(grasp->y());
    s << "<path d='M" << num(gx - 6) << " " << num(gy) << " h12 M" << num(gx) << " " << num(gy - 6)
      << " v12' stroke='#000' stroke-width='2'/>";
  }
  s << "</svg>";
  return s.str();
}

}  // namespace

nlohmann::json run_result_json(const sim::UnloadResult& r) {
  nlohmann::json picks = nlohmann::json::array();
  for (const sim::PickRecord& p : r.picks) {
    nlohmann::json j = {{"box", p.box ? nlohmann::json(*p.box) : nlohmann::json(nullptr)},
                        {"grasp", pose_to_json(p.T_pallet_grasp)},
                        {"ok", p.ok},
                        {"cycle_s", p.cycle_s},
                        {"perception_s", p.perception_s},
                        {"grasp_offset_mm", finite_or_null(p.grasp_offset_mm)}};
    if (!p.ok) j["reason"] = p.reason;
    picks.push_back(std::move(j));
  }
  return {{"picks", picks},
          {"picked", r.picked},
          {"failed", r.failed},
          {"interventions", r.interventions},
          {"intervention_reasons", r.intervention_reasons},
          {"pallet_empty", r.pallet_empty},
          {"time_s", r.time_s},
          {"perception_s", r.perception_s},
          {"picks_per_hour", r.picks_per_hour},
          {"left", r.left}};
}

std::string format_run_report_html(const ReportInput& in) {
  const sim::UnloadResult& r = *in.result;
  std::ostringstream h;
  h << "<!DOCTYPE html><html><head><meta charset='utf-8'><title>" << html_escape(in.title)
    << "</title><style>body{font-family:sans-serif;margin:20px;color:#222}"
       "table{border-collapse:collapse}td,th{border:1px solid #ccc;padding:2px 6px;"
       "font-size:12px;text-align:left}.pick{display:inline-block;margin:6px;vertical-align:top;"
       "font-size:12px;border:1px solid #ddd;padding:4px}.ok{color:#070}.bad{color:#b00}"
       "</style></head><body><h1>"
    << html_escape(in.title) << "</h1>";
  h << "<p><b>" << r.picked << "</b> picked, <b>" << r.failed << "</b> failed, <b>"
    << r.interventions << "</b> interventions; " << r.left.size() << " boxes left; total "
    << num(r.time_s) << " s (robot " << num(r.robot_s) << " s, perception "
    << num(1e3 * r.perception_s, 2) << " ms): <b>" << num(r.picks_per_hour, 0)
    << "</b> picks per hour. " << (r.pallet_empty ? "The flow declared the pallet empty." : "")
    << "</p>";
  for (const std::string& why : r.intervention_reasons)
    h << "<p class='bad'>Human intervention: " << html_escape(why) << "</p>";
  // Timeline: one bar per pick, robot time grey, perception time blue (to scale).
  double tmax = 1e-9;
  for (const auto& p : r.picks) tmax = std::max(tmax, p.cycle_s);
  h << "<h2>Timeline (cycle time per pick)</h2><svg xmlns='http://www.w3.org/2000/svg' width='640' "
       "height='"
    << 14 * r.picks.size() + 10 << "'>";
  for (size_t i = 0; i < r.picks.size(); ++i) {
    const auto& p = r.picks[i];
    const double w = 520.0 * p.cycle_s / tmax, wp = 520.0 * p.perception_s / tmax;
    h << "<text x='0' y='" << 14 * i + 11 << "' font-size='10'>" << i + 1
      << "</text><rect x='30' y='" << 14 * i + 2 << "' width='" << num(w) << "' height='10' fill='"
      << (p.ok ? "#999" : "#d66") << "'/><rect x='30' y='" << 14 * i + 2 << "' width='"
      << num(std::max(wp, 0.5)) << "' height='10' fill='#2060d0'/><text x='" << num(36 + w)
      << "' y='" << 14 * i + 11 << "' font-size='10'>" << num(p.cycle_s, 2) << " s</text>";
  }
  h << "</svg>";
  // Pallet views: before each pick, with what the flow detected just before choosing it.
  h << "<h2>Pallet before each pick (top view; red = the box lifted, blue = detections, cross = "
       "grasp)</h2>";
  std::vector<Vec3> detections;
  size_t pick = 0;
  for (const cell::FlowStep& s : in.log->steps()) {
    if (s.kind == cell::StepKind::kDetect) detections = s.points_pallet;
    if (s.kind != cell::StepKind::kChoice || pick >= r.picks.size()) continue;
    const auto& p = r.picks[pick++];
    h << "<div class='pick'>"
      << "pick " << pick << ": "
      << (p.ok ? "<span class='ok'>box " + std::to_string(p.box.value_or(-1)) + "</span>"
               : "<span class='bad'>failed: " + html_escape(p.reason) + "</span>")
      << "<br>" << num(p.cycle_s, 2) << " s, offset "
      << (std::isfinite(p.grasp_offset_mm) ? num(p.grasp_offset_mm, 1) + " mm" : "-") << "<br>"
      << top_view(*in.scene, p.present_before, p.box, detections, p.T_pallet_grasp.translation())
      << "</div>";
  }
  std::vector<bool> after(in.scene->boxes.size(), false);
  for (const int i : r.left) after[static_cast<size_t>(i)] = true;
  h << "<div class='pick'>after the last pick<br><br>"
    << top_view(*in.scene, after, std::nullopt, {}, std::nullopt) << "</div>";
  h << "<h2>Every step</h2><table><tr><th>clock (s)</th><th>step</th><th>tool (base frame, "
       "mm)</th><th>perception (ms)</th><th>what and why</th></tr>";
  for (const cell::FlowStep& s : in.log->steps()) {
    const Vec3 t = s.T_base_tool.translation();
    h << "<tr><td>" << num(s.clock_s, 2) << "</td><td>" << cell::to_string(s.kind) << "</td><td>"
      << num(t.x(), 0) << ", " << num(t.y(), 0) << ", " << num(t.z(), 0) << "</td><td>"
      << (s.perception_s > 0 ? num(1e3 * s.perception_s, 3) : "") << "</td><td>"
      << html_escape(s.detail) << "</td></tr>";
  }
  h << "</table></body></html>\n";
  return h.str();
}

std::string write_run_report(const std::string& dir, const ReportInput& in) {
  const std::string path = (std::filesystem::path(dir) / "report.html").string();
  write_file_atomic(path, format_run_report_html(in));
  return path;
}

}  // namespace depal::io
