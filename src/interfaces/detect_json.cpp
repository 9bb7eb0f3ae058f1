#include "depal/interfaces/detect_json.hpp"

#include <cmath>
#include <stdexcept>
#include <vector>

#include "depal/sim/label_boundary.hpp"

namespace depal::io {

namespace {

nlohmann::json vec(const Vec3& v) {
  return nlohmann::json::array({v.x(), v.y(), v.z()});
}

}  // namespace

nlohmann::json detection_json(const algo::Detect3dResult& r, const algo::ModelDatabase& db) {
  nlohmann::json boxes = nlohmann::json::array();
  for (const algo::DetectedBox& b : r.boxes) {
    Quat q(b.box.T_world_box.linear());
    q.normalize();
    if (q.w() < 0.0) q.coeffs() = -q.coeffs();
    boxes.push_back({
        {"model", db.models[static_cast<size_t>(b.model)].model.name},
        {"kind", b.kind == algo::BoxKind::kBox ? "box" : "surface"},
        {"position_mm", vec(b.box.centre())},
        {"quaternion_wxyz", {q.w(), q.x(), q.y(), q.z()}},
        {"size_mm", vec(b.box.size_mm)},
        {"grasp", {{"position_mm", vec(b.grasp_position)}, {"normal", vec(b.grasp_normal)}}},
        {"graspable", b.graspable},
        {"free", b.free},
        {"reason", b.reason},
        {"evidence",
         {{"compatible_vertices", b.compatible_vertices},
          {"grasp_face_coverage", b.coverage},
          {"plane_rms_mm", b.plane_rms_mm},
          {"min_side_support", b.min_side_support},
          {"contradiction_fraction", b.contradiction_fraction},
          {"points_on_top", b.on_top}}},
    });
  }
  nlohmann::json reasons = nlohmann::json::object();
  for (size_t i = 0; i < r.recognition.rejections.size(); ++i)
    reasons[algo::to_string(static_cast<algo::Rejection>(i))] = r.recognition.rejections[i];
  const algo::Detect3dTimings& t = r.timing;
  return {
      {"boxes", boxes},
      {"rejected", r.recognition.refused},
      {"rejections", reasons},
      {"stages",
       {{"filter",
         {{"valid_pixels", r.valid_pixels},
          {"mixed_removed", r.mixed_removed},
          {"spikes_removed", r.spikes_removed},
          {"isolated_removed", r.isolated_removed}}},
        {"edges",
         {{"lines_scanned", r.lines_scanned},
          {"jump_pixels", r.jump_pixels},
          {"crease_pixels", r.crease_pixels}}},
        {"lines",
         {{"components", r.components},
          {"small_components", r.small_components},
          {"lines", r.lines.size()}}},
        {"vertices", {{"candidates", r.vertex_candidates}, {"vertices", r.vertices.size()}}},
        {"recognition",
         {{"hypotheses", r.recognition.hypotheses},
          {"image_tests", r.recognition.evidence_tests},
          {"budget_exhausted", r.recognition.budget_exhausted}}},
        {"time_ms",
         {{"rotate", t.rotate},
          {"filter", t.filter},
          {"edges_rows", t.edges_rows},
          {"edges_cols", t.edges_cols},
          {"components", t.components},
          {"lines", t.lines},
          {"vertices", t.vertices},
          {"recognition", t.recognition},
          {"total", t.total}}}}},
  };
}

Image detection_overlay(const algo::Detect3dResult& r) {
  const OrganizedCloud& c = r.cloud_detect;
  std::vector<double> height(c.points_mm.size());
  for (size_t i = 0; i < height.size(); ++i)
    height[i] = OrganizedCloud::valid(c.points_mm[i]) ? c.points_mm[i].z() : std::nan("");
  Image img = gray_image(std::max(1, c.width), std::max(1, c.height), height);
  // Grasp faces: the pixels whose points lie on the face (detection frame).
  for (size_t k = 0; k < r.boxes.size(); ++k) {
    OrientedBox box = r.boxes[k].box;
    box.T_world_box = r.T_detect_cloud * box.T_world_box;
    const algo::FaceFrame f = algo::face_frame(box, r.boxes[k].grasp_face);
    const Rgb colour = r.boxes[k].graspable ? Rgb{0, 220, 0} : Rgb{255, 150, 0};
    for (int y = 0; y < c.height; ++y)
      for (int x = 0; x < c.width; ++x) {
        const Vec3& p = c.at(y, x);
        if (!OrganizedCloud::valid(p)) continue;
        const Vec3 d = p - f.centre;
        if (std::abs(d.dot(f.normal)) < 20.0 && std::abs(d.dot(f.u)) <= f.half.x() &&
            std::abs(d.dot(f.v)) <= f.half.y())
          img.set(x, y, colour, 0.45);
      }
  }
  for (int y = 0; y < r.edges.height; ++y)
    for (int x = 0; x < r.edges.width; ++x) {
      const auto fl = r.edges.flags[static_cast<size_t>(y * r.edges.width + x)];
      if (fl & (algo::kRowJump | algo::kColJump))
        img.set(x, y, {230, 30, 30});
      else if (fl)
        img.set(x, y, {40, 200, 40});
    }
  for (const algo::EdgeLine& l : r.lines)
    draw_line(img, l.image_start, l.image_end, {40, 140, 255});
  for (const algo::SceneVertex& v : r.vertices) draw_cross(img, v.pixel, 3, {255, 230, 0});
  return img;
}

void draw_label_score(Image& img, const OrganizedCloud& labelled,
                      std::span<const algo::SceneVertex> vertices, double radius_px) {
  const int w = labelled.width, h = labelled.height;
  if (labelled.label.size() != static_cast<size_t>(w) * static_cast<size_t>(h))
    throw std::invalid_argument("label overlay: the cloud has no label per pixel");
  const auto cls = [&](int x, int y) {
    return sim::mosd_class(labelled.label[static_cast<size_t>(y * w + x)]);
  };
  // A pixel is on a boundary when its right or lower neighbour has another class (both labelled).
  const auto differ = [](int a, int b) { return a >= 0 && b >= 0 && a != b; };
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      if ((x + 1 < w && differ(cls(x, y), cls(x + 1, y))) ||
          (y + 1 < h && differ(cls(x, y), cls(x, y + 1))))
        img.set(x, y, {230, 0, 230});
  for (const algo::SceneVertex& v : vertices) {
    const Rgb c =
        sim::near_label_boundary(labelled, v.pixel, radius_px) ? Rgb{0, 230, 230}
        : sim::near_shadowed_label_boundary(labelled, v.pixel, radius_px, sim::kDefaultMaxShadowPx)
            ? Rgb{255, 160, 0}
            : Rgb{255, 40, 40};
    draw_circle(img, v.pixel, radius_px + 1.0, c);
  }
}

}  // namespace depal::io
