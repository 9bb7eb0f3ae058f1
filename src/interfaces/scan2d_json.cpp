#include "depal/interfaces/scan2d_json.hpp"

#include <stdexcept>

#include "depal/geometry/pose.hpp"

namespace depal::io {

namespace {

using nlohmann::json;

json xy(const Vec2& p) {
  return json::array({p.x(), p.y()});
}
json xyz(const Vec3& p) {
  return json::array({p.x(), p.y(), p.z()});
}

json stat_json(const sim::ErrorStat& s) {
  return {{"mean", s.mean}, {"std", s.stddev}, {"count", s.count}};
}

json eval_json(const sim::CornerEvalResult& r) {
  return {{"scans", r.scans},
          {"truth_corners", r.truth_corners},
          {"reported_corners", r.detected},
          {"found", r.matched},
          {"false_corners", r.false_corners},
          {"false_short_side", r.false_short_side},
          {"ignored", r.ignored()},
          {"dont_care_truth", r.dont_care()},
          {"excluded_truth",
           {{"short_side", r.short_side},
            {"few_beams", r.few_beams},
            {"boundary_band", r.boundary_band}}},
          {"ignored_detections",
           {{"few_beams", r.ignored_few_beams}, {"boundary_band", r.ignored_boundary_band}}},
          {"recall", r.recall()},
          {"false_rate", r.false_rate()},
          {"magnitude_error_deg", stat_json(r.magnitude_deg)},
          {"orientation_error_deg", stat_json(r.orientation_deg)},
          {"position_error_x_mm", stat_json(r.x_mm)},
          {"position_error_y_mm", stat_json(r.y_mm)},
          {"distance_mm", stat_json(r.distance_mm)},
          {"max_distance_mm", r.max_distance_mm}};
}

}  // namespace

const char* method_name(algo::SegmentationMethod method) {
  return method == algo::SegmentationMethod::kPaper ? "paper" : "robust";
}

algo::SegmentationMethod parse_method(const std::string& name) {
  if (name == "paper") return algo::SegmentationMethod::kPaper;
  if (name == "robust") return algo::SegmentationMethod::kRobust;
  throw std::invalid_argument("unknown method '" + name + "' (expected paper or robust)");
}

json corner_json(const algo::Corner& c) {
  return {{"x_mm", c.position.x()},
          {"y_mm", c.position.y()},
          {"sides_deg", json::array({rad2deg(c.side_rad[0]), rad2deg(c.side_rad[1])})},
          {"magnitude_deg", rad2deg(c.magnitude_rad)}};
}

json scan2d_result_json(const algo::LayerScanResult& r, algo::SegmentationMethod method,
                        const std::vector<algo::GraspPlan>* grasps) {
  json corners = json::array();
  for (const auto& c : r.corners) corners.push_back(corner_json(c));
  json segments = json::array();
  for (const auto& s : r.segmentation.segments) {
    segments.push_back(
        {{"first_beam", r.beam_index[static_cast<size_t>(s.first)]},
         {"last_beam", r.beam_index[static_cast<size_t>(s.last)]},
         {"start_mm", xy(s.start)},
         {"end_mm", xy(s.end)},
         {"normal", xy(s.line.normal)},
         {"offset_mm", s.line.offset},
         {"direction_deg", rad2deg(std::atan2(s.line.direction.y(), s.line.direction.x()))},
         {"length_mm", s.length_mm()},
         {"support", s.support},
         {"rms_mm", s.line.rms}});
  }
  const auto& t = r.segmentation.timing;
  json out = {{"method", method_name(method)},
              {"corners", corners},
              {"segments", segments},
              {"rho_mm", r.segmentation.rho_mm},
              {"t_split_mm", r.segmentation.t_split_mm},
              {"timings_us",
               {{"quality", t.quality_us},
                {"split", t.split_us},
                {"approximation", t.approximation_us},
                {"merge", t.merge_us},
                {"edges", t.edges_us},
                {"corners", r.corners_us},
                {"total", r.total_us}}}};
  if (grasps) {
    json g = json::array();
    for (const auto& p : *grasps) {
      json plan = {
          {"grasp_a_mm", xyz(p.grasp_a_sensor)},
          {"grasp_b_mm", xyz(p.grasp_b_sensor)},
          {"test_mm", xyz(p.test_sensor)},
          {"test_possible", p.test_possible},
          {"case", p.known_case ? (*p.known_case == algo::GraspCase::kA ? "A" : "B") : "unknown"},
          {"case_reason", p.case_reason},
          {"T_sensor_corner", to_row_major(p.T_sensor_corner)}};
      g.push_back(plan);
    }
    out["grasps"] = g;
  }
  return out;
}

json layer_sample_json(const sim::LayerScanSample& s, const std::string& scan_file) {
  json corners = json::array();
  for (const auto& c : s.corners) {
    corners.push_back({{"x_mm", c.position_sensor.x()},
                       {"y_mm", c.position_sensor.y()},
                       {"sides_deg", json::array({rad2deg(c.side_rad[0]), rad2deg(c.side_rad[1])})},
                       {"magnitude_deg", 90.0},
                       {"visible_mm", json::array({c.visible_mm[0], c.visible_mm[1]})},
                       {"seen_mm", json::array({c.seen_mm[0], c.seen_mm[1]})},
                       {"beams", json::array({c.beams[0], c.beams[1]})},
                       {"box", c.box}});
  }
  const Vec3& b = s.pallet.box_size_mm;
  return {{"scan", scan_file},
          {"seed", s.seed},
          {"box_mm", json::array({b.x(), b.y(), b.z()})},
          {"layers", s.pallet.layers},
          {"pattern", s.pallet.pattern == sim::LayerPattern::kGrid ? "grid" : "scattered"},
          {"yaw_jitter_deg", s.pallet.yaw_jitter_deg},
          {"gap_mm", json::array({s.pallet.gap_min_mm, s.pallet.gap_max_mm})},
          {"top_layer_boxes", s.top_layer_end - s.top_layer_first},
          {"background_wall", s.background_wall},
          {"sensor_corner", s.sensor_corner},
          {"sensor_distance_mm", s.sensor_distance_mm},
          {"T_world_sensor", to_row_major(s.T_world_sensor)},
          {"corners", corners}};
}

json eval2d_json(const sim::LayerScanSetConfig& set, const sim::CornerEvalConfig& eval,
                 const sim::CornerEvalResult& paper, const sim::CornerEvalResult& robust,
                 const sim::CornerEvalResult& paper_strict,
                 const sim::CornerEvalResult& robust_strict) {
  return {{"seed", set.seed},
          {"count", set.count},
          {"match_distance_mm", eval.match_distance_mm},
          {"min_seen_mm", eval.min_seen_mm},
          {"boundary_band_mm", eval.boundary_band_mm},
          {"min_beams", eval.min_beams},
          {"paper", eval_json(paper)},
          {"robust", eval_json(robust)},
          {"strict", {{"paper", eval_json(paper_strict)}, {"robust", eval_json(robust_strict)}}}};
}

}  // namespace depal::io
