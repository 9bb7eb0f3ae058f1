#include "depal/cell/layer_flow.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <stdexcept>

#include "depal/geometry/pose.hpp"

namespace depal::cell {

namespace {

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

Vec3 horizontal(const Vec3& v) {
  return Vec3(v.x(), v.y(), 0.0).normalized();
}

std::string fmt(const char* f, double a, double b = 0.0, double c = 0.0) {
  char buf[160];
  std::snprintf(buf, sizeof buf, f, a, b, c);
  return buf;
}

}  // namespace

Layer2dFlow::Layer2dFlow(const CellConfig& cell, const Layer2dFlowConfig& config, Robot& robot,
                         Gripper& gripper, LineScanner& scanner, LayerDetector detector)
    : cell_(cell),
      config_(config),
      robot_(robot),
      gripper_(gripper),
      scanner_(scanner),
      detector_(std::move(detector)),
      motion_(cell_, robot_, log_),
      level_z_(first_scan_height()) {
  cell_.validate();
}

double Layer2dFlow::first_scan_height() const {
  // Eq. (1) gives T_h above the ground; the pallet frame's z = 0 is H_p above the ground.
  return cell_.max_heap_height_mm - 0.5 * cell_.layer_height_mm;
}

Iso3 Layer2dFlow::scan_pose(double z_pallet, int view) const {
  const Vec2 corner(-0.5 * cell_.pallet_size_mm.x(), -0.5 * cell_.pallet_size_mm.y());
  const Vec2 inward = Vec2(1.0, 1.0).normalized();
  const Vec2 xy = corner - cell_.corner_offset_mm * inward;
  Iso3 T = Iso3::Identity();
  T.linear() = rot_z(std::atan2(inward.y(), inward.x()));  // x_s along the bisector, z_s up
  T.translation() = Vec3(xy.x(), xy.y(), z_pallet);
  return view == 0 ? T : T * cell_.review_moves.at(static_cast<size_t>(view - 1));
}

NextPick Layer2dFlow::intervention(std::string reason) {
  ++counters_.interventions;
  motion_.note(StepKind::kIntervention, reason);
  return HumanIntervention{std::move(reason)};
}

std::vector<Layer2dFlow::Candidate> Layer2dFlow::verify(const std::vector<LayerCorner>& corners,
                                                        const Iso3& T_ps) {
  const double L = cell_.box_size_mm.x(), W = cell_.box_size_mm.y();
  const Vec2 half = 0.5 * cell_.pallet_size_mm + Vec2::Constant(config_.footprint_margin_mm);
  std::vector<Candidate> out;
  for (const LayerCorner& k : corners) {
    Candidate c;
    c.corner = T_ps * Vec3(k.p_sensor.x(), k.p_sensor.y(), 0.0);
    const Vec3 a = horizontal(T_ps.linear() * Vec3(k.side_a.x(), k.side_a.y(), 0.0));
    const Vec3 b = horizontal(T_ps.linear() * Vec3(k.side_b.x(), k.side_b.y(), 0.0));
    const bool a_is_long = k.seen_a_mm >= k.seen_b_mm;
    c.x_c = a_is_long ? a : b;
    c.y_c = a_is_long ? b : a;
    c.seen_x = a_is_long ? k.seen_a_mm : k.seen_b_mm;
    // Either orientation case must give a box on the pallet, else this is no box of the layer.
    bool fits = false;
    for (const auto& [ex, ey] : {std::pair{L, W}, std::pair{W, L}}) {
      bool inside = true;
      for (const double u : {0.0, ex})
        for (const double v : {0.0, ey}) {
          const Vec3 p = c.corner + u * c.x_c + v * c.y_c;
          inside = inside && std::abs(p.x()) <= half.x() && std::abs(p.y()) <= half.y();
        }
      fits = fits || inside;
    }
    if (!fits) {
      motion_.note(StepKind::kRefuse, fmt("corner at (%.0f, %.0f) mm: no box of the layer size "
                                          "fits on the pallet there",
                                          c.corner.x(), c.corner.y()));
      continue;
    }
    out.push_back(c);
  }
  // Nearest to the sensor first: the corner whose box hides the others.
  const Vec3 s = T_ps.translation();
  std::sort(out.begin(), out.end(), [&](const Candidate& p, const Candidate& q) {
    return (p.corner - s).head<2>().norm() < (q.corner - s).head<2>().norm();
  });
  return out;
}

NextPick Layer2dFlow::grasp(const Candidate& c) {
  const double L = cell_.box_size_mm.x(), W = cell_.box_size_mm.y();
  // Layers stand on the pallet top (z = 0): the scan plane cuts the layer whose top is here.
  const double z_top = (std::floor(level_z_ / cell_.layer_height_mm) + 1.0) * cell_.layer_height_mm;
  const Vec3 up = Vec3::UnitZ() * cell_.approach_mm;
  const Vec3 corner_top(c.corner.x(), c.corner.y(), z_top);
  bool case_b = true;
  if (L - W < 1e-6) {
    motion_.note(StepKind::kTest, "square boxes: no orientation test needed");
  } else if (c.seen_x > W + config_.side_evidence_mm) {
    motion_.note(StepKind::kTest, fmt("side seen over %.0f mm > W = %.0f mm: it is the L side, "
                                      "case B without a test",
                                      c.seen_x, W));
  } else {
    // Paper: touch the top where the cup lies on the box only in case B. The cup centred on
    // the case-A edge (x_c = W) straddles that edge in case A and lies on the face in case B.
    const Vec3 test = corner_top + W * c.x_c + 0.5 * W * c.y_c;
    const double yaw = std::atan2(c.x_c.y(), c.x_c.x());
    if (!motion_.move_tool(tool_down_pose(test + up, yaw), "orientation test: above") ||
        !motion_.move_tool(tool_down_pose(test, yaw), "orientation test: touch"))
      return intervention("orientation-test pose refused (see the refusal above)");
    robot_.dwell(cell_.gripper.touch_s);
    const double vac = gripper_.vacuum_kpa();
    case_b = vac >= cell_.gripper.vacuum_threshold_kpa;
    motion_.note(StepKind::kTest, fmt("vacuum %.1f kPa vs threshold %.1f kPa: ", vac,
                                      cell_.gripper.vacuum_threshold_kpa) +
                                      (case_b ? "sealed, case B (L along the first side)"
                                              : "leaking, case A (W along the first side)"));
    if (!motion_.move_tool(tool_down_pose(test + up, yaw), "orientation test: retreat"))
      return intervention("orientation-test retreat refused");
  }
  const Vec3 long_axis = case_b ? c.x_c : c.y_c;
  const Vec3 G = case_b ? corner_top + 0.5 * L * c.x_c + 0.5 * W * c.y_c
                        : corner_top + 0.5 * W * c.x_c + 0.5 * L * c.y_c;
  double yaw = std::atan2(long_axis.y(), long_axis.x());
  if (yaw > 0.5 * kPi) yaw -= kPi;  // a rectangle's yaw is defined mod pi: keep the wrist calm
  if (yaw <= -0.5 * kPi) yaw += kPi;
  const Iso3 T_pallet_grasp = tool_down_pose(G, yaw);
  for (const Iso3& T : {T_pallet_grasp, tool_down_pose(G + up, yaw)}) {
    const std::string why = motion_.refusal(T);
    if (!why.empty()) {
      motion_.note(StepKind::kRefuse, "grasp refused: " + why);
      return intervention("grasp outside the workspace: " + why);
    }
  }
  const std::uint64_t id = next_id_++;
  outstanding_ = id;
  FlowStep s;
  s.kind = StepKind::kChoice;
  s.clock_s = robot_.clock_s();
  s.T_base_tool = motion_.to_base(T_pallet_grasp);
  s.detail = fmt("grasp %.0f: top centre (%.1f, %.1f) mm", static_cast<double>(id), G.x(), G.y()) +
             fmt(", yaw %.1f deg, case ", rad2deg(yaw)) + (case_b ? "B" : "A");
  s.points_pallet = {c.corner, G};
  log_.add(std::move(s));
  return Grasp{id, motion_.to_base(T_pallet_grasp)};
}

NextPick Layer2dFlow::next_pick() {
  if (outstanding_)
    throw std::logic_error("next_pick() before report_result() of grasp " +
                           std::to_string(*outstanding_));
  if (empty_) return PalletEmpty{};
  if (failures_in_a_row_ >= config_.max_failures_per_spot) {
    failures_in_a_row_ = 0;
    return intervention(std::to_string(config_.max_failures_per_spot) +
                        " grasps in a row failed: check the box and the gripper");
  }
  const int views = 1 + static_cast<int>(cell_.review_moves.size());
  while (true) {
    if (level_z_ < 0.0) {
      empty_ = true;
      motion_.note(StepKind::kEmpty, "scan height below the pallet top (H_p): pallet empty");
      return PalletEmpty{};
    }
    bool descend = false;
    for (int view = 0; view < views && !descend; ++view) {
      if (view > 0)
        motion_.note(StepKind::kReview, "no corner found: re-view move " + std::to_string(view));
      if (!motion_.move_sensor(scan_pose(level_z_, view),
                               view == 0 ? "layer scan pose" : "re-view pose")) {
        if (view == 0) return intervention("layer scan pose refused (see the refusal above)");
        continue;
      }
      const PolarScan scan = scanner_.scan();
      robot_.dwell(scanner_.scan_time_s());
      const Iso3 T_ps = motion_.T_pallet_sensor();
      const Vec2 half = 0.5 * cell_.pallet_size_mm + Vec2::Constant(config_.area_margin_mm);
      int in_area = 0;
      for (const Beam& b : scan.beams) {
        if (!b.valid()) continue;
        const Vec2 q = b.point_sensor();
        const Vec3 p = T_ps * Vec3(q.x(), q.y(), 0.0);
        in_area += std::abs(p.x()) <= half.x() && std::abs(p.y()) <= half.y();
      }
      motion_.note(StepKind::kScan,
                   fmt("scan at z = %.0f mm: %.0f points in the scanning area", level_z_, in_area),
                   in_area);
      if (in_area == 0) {
        if (view == 0) descend = true;
        continue;
      }
      const auto t0 = std::chrono::steady_clock::now();
      const std::vector<LayerCorner> corners = detector_(scan);
      const double perception_s = seconds_since(t0);
      auto candidates = verify(corners, T_ps);
      FlowStep d;
      d.kind = StepKind::kDetect;
      d.clock_s = robot_.clock_s();
      d.T_base_tool = robot_.pose();
      d.detections = static_cast<int>(candidates.size());
      d.perception_s = perception_s;
      d.detail = fmt("%.0f corners detected, %.0f verified", static_cast<double>(corners.size()),
                     static_cast<double>(candidates.size()));
      for (const auto& c : candidates) d.points_pallet.push_back(c.corner);
      log_.add(std::move(d));
      if (!candidates.empty()) return grasp(candidates.front());
    }
    if (!descend)
      return intervention(fmt("no box corner found at z = %.0f mm after %.0f re-view moves",
                              level_z_, static_cast<double>(views - 1)));
    motion_.note(StepKind::kDescend,
                 fmt("no points at z = %.0f mm: layer empty, down by L_h = %.0f mm", level_z_,
                     cell_.layer_height_mm));
    level_z_ -= cell_.layer_height_mm;
  }
}

void Layer2dFlow::report_result(std::uint64_t id, bool ok, std::optional<double> vacuum_kpa) {
  if (!outstanding_ || *outstanding_ != id)
    throw std::logic_error("report_result() for grasp " + std::to_string(id) +
                           " that is not outstanding");
  outstanding_.reset();
  if (ok) {
    ++counters_.picked;
    failures_in_a_row_ = 0;
  } else {
    ++counters_.failed;
    ++failures_in_a_row_;
  }
  motion_.note(StepKind::kResult,
               "grasp " + std::to_string(id) + (ok ? ": picked" : ": failed") +
                   (vacuum_kpa ? fmt(" (vacuum %.1f kPa)", *vacuum_kpa) : std::string()));
}

}  // namespace depal::cell
