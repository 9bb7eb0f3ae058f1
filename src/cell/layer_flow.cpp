#include "depal/cell/layer_flow.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <stdexcept>

#include "depal/geometry/pose.hpp"

namespace depal::cell {

namespace {

using algo::GraspCase;

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

Vec3 horizontal(const Vec3& v) {
  return Vec3(v.x(), v.y(), 0.0).normalized();
}

std::string fmt(const char* f, double a, double b = 0.0, double c = 0.0) {
  char buf[200];
  std::snprintf(buf, sizeof buf, f, a, b, c);
  return buf;
}

const char* name(GraspCase c) {
  return c == GraspCase::kA ? "A" : "B";
}

int index(GraspCase c) {
  return c == GraspCase::kA ? 0 : 1;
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
  ledger_.count_intervention();
  motion_.note(StepKind::kIntervention, reason);
  return HumanIntervention{std::move(reason)};
}

std::vector<Layer2dFlow::Candidate> Layer2dFlow::verify(const std::vector<algo::Corner>& corners,
                                                        const std::vector<Vec2>& points_sensor) {
  const double L = cell_.box_size_mm.x(), W = cell_.box_size_mm.y();
  const Vec2 half = 0.5 * cell_.pallet_size_mm + Vec2::Constant(config_.footprint_margin_mm);
  // Layers stand on the pallet top (z = 0): the scan plane cuts the layer whose top is here.
  const double z_top = (std::floor(level_z_ / cell_.layer_height_mm) + 1.0) * cell_.layer_height_mm;
  algo::GraspConfig gc;
  gc.box_size_mm = cell_.box_size_mm;
  gc.plane_to_top_mm = z_top - level_z_;
  gc.pad_size_mm = cell_.gripper.cup_size_mm;
  const Iso3 T_pt = motion_.T_pallet_tool();
  const Iso3 T_ps = T_pt * cell_.T_tool_sensor;
  const double m = config_.see_through_margin_mm;
  std::vector<Candidate> out;
  for (const algo::Corner& k : corners) {
    Candidate c;
    c.plan = algo::plan_grasp(k, gc);
    c.T_pallet_tool_scan = T_pt;
    const Iso3 T_pc = T_ps * c.plan.T_sensor_corner;
    c.corner_pallet = T_pc.translation();
    // Sensor-plane points into the corner frame's x_c, y_c (the scan plane is horizontal).
    const Mat2 R_cs = c.plan.T_sensor_corner.linear().topLeftCorner<2, 2>().transpose();
    std::string why;
    bool fits = false;
    for (const GraspCase g : {GraspCase::kA, GraspCase::kB}) {
      const double ex = g == GraspCase::kA ? W : L;  // footprint along x_c
      const double ey = g == GraspCase::kA ? L : W;  // ... and along y_c
      bool on_pallet = true;
      for (const double u : {0.0, ex})
        for (const double v : {0.0, ey}) {
          const Vec3 p = T_pc * Vec3(u, v, 0.0);
          on_pallet = on_pallet && std::abs(p.x()) <= half.x() && std::abs(p.y()) <= half.y();
        }
      fits = fits || on_pallet;
      // Physical evidence on the case: the box would hide these points.
      int inside = 0;
      for (const Vec2& p : points_sensor) {
        const Vec2 q = R_cs * (p - k.position);
        inside += q.x() > m && q.x() < ex - m && q.y() > m && q.y() < ey - m;
      }
      c.case_possible[static_cast<size_t>(index(g))] = inside < config_.see_through_points;
      if (inside >= config_.see_through_points)
        why += std::string(" case ") + name(g) +
               fmt(": %.0f scan points inside its footprint;", static_cast<double>(inside));
    }
    // Boxes may overhang the pallet a little (footprint_margin_mm), not a whole box side: a
    // corner where neither case fits on the pallet is no corner of a box of this layer.
    if (!fits) why += " the box would overhang the pallet in either case;";
    if (!fits || (!c.case_possible[0] && !c.case_possible[1])) {
      motion_.note(StepKind::kRefuse,
                   fmt("corner at (%.0f, %.0f) mm refused, no box of the layer size stands there:",
                       c.corner_pallet.x(), c.corner_pallet.y()) +
                       why);
      continue;
    }
    out.push_back(c);
  }
  // Nearest to the sensor first: the corner whose box hides the others.
  const Vec3 s = T_ps.translation();
  std::sort(out.begin(), out.end(), [&](const Candidate& p, const Candidate& q) {
    return (p.corner_pallet - s).head<2>().norm() < (q.corner_pallet - s).head<2>().norm();
  });
  return out;
}

std::optional<NextPick> Layer2dFlow::grasp(const Candidate& c) {
  const algo::GraspPlan& plan = c.plan;
  // Eq. 2 at the scan pose: ^P X = ^P T_T * ^T T_S * ^S T_C * ^C X.
  const auto in_pallet = [&](GraspCase g) {
    return Vec3(c.T_pallet_tool_scan * algo::grasp_in_tool(cell_.T_tool_sensor, plan, g));
  };
  const Iso3 T_ps = c.T_pallet_tool_scan * cell_.T_tool_sensor;
  const Vec3 x_c = horizontal(T_ps.linear() * plan.T_sensor_corner.linear().col(0));
  const Vec3 y_c = horizontal(T_ps.linear() * plan.T_sensor_corner.linear().col(1));
  const Vec3 up = Vec3::UnitZ() * cell_.approach_mm;
  const auto refuse = [&](const std::string& why) -> std::optional<NextPick> {
    motion_.note(
        StepKind::kRefuse,
        fmt("corner at (%.0f, %.0f) mm refused: ", c.corner_pallet.x(), c.corner_pallet.y()) + why);
    return std::nullopt;
  };
  GraspCase gcase = GraspCase::kB;
  if (c.case_possible[0] != c.case_possible[1]) {
    gcase = c.case_possible[0] ? GraspCase::kA : GraspCase::kB;
    motion_.note(StepKind::kTest, std::string("the scan rules out case ") +
                                      name(gcase == GraspCase::kA ? GraspCase::kB : GraspCase::kA) +
                                      ": case " + name(gcase) + " without a test");
  } else if ((plan.grasp_a_sensor - plan.grasp_b_sensor).norm() < 1.0) {
    motion_.note(StepKind::kTest, "square boxes: no orientation test needed");
  } else if (!plan.test_possible) {
    return refuse(fmt("L - W = %.0f mm is too small for the %.0f mm cup to tell case A from B",
                      plan.length_mm - plan.width_mm, cell_.gripper.cup_size_mm));
  } else {
    // Paper: touch the top where the cup lies on the box only in case B (plan.test_sensor).
    const Vec3 test = T_ps * plan.test_sensor;
    const double yaw = std::atan2(x_c.y(), x_c.x());
    if (!motion_.move_tool(tool_down_pose(test + up, yaw), "orientation test: above") ||
        !motion_.move_tool(tool_down_pose(test, yaw), "orientation test: touch"))
      return refuse("orientation-test pose refused (see the refusal above)");
    robot_.dwell(cell_.gripper.touch_s);
    const double vac = gripper_.vacuum_kpa();
    const std::optional<GraspCase> seen = algo::orientation_from_vacuum(
        vac, algo::VacuumTestConfig{cell_.gripper.vacuum_threshold_kpa, config_.leaking_max_kpa});
    const std::string reading = fmt("vacuum %.1f kPa (sealed >= %.1f, leaking <= %.1f kPa): ", vac,
                                    cell_.gripper.vacuum_threshold_kpa, config_.leaking_max_kpa);
    if (!motion_.move_tool(tool_down_pose(test + up, yaw), "orientation test: retreat"))
      return refuse("orientation-test retreat refused");
    if (!seen) return refuse(reading + "no decision");
    gcase = *seen;
    motion_.note(StepKind::kTest,
                 reading + (gcase == GraspCase::kB ? "sealed, case B (L along the first side)"
                                                   : "leaking, case A (W along the first side)"));
    if (!c.case_possible[static_cast<size_t>(index(gcase))])
      return refuse(std::string("the vacuum test says case ") + name(gcase) +
                    " but the scan rules it out");
  }
  const Vec3 G = in_pallet(gcase);
  const Vec3 long_axis = gcase == GraspCase::kB ? x_c : y_c;
  double yaw = std::atan2(long_axis.y(), long_axis.x());
  if (yaw > 0.5 * kPi) yaw -= kPi;  // a rectangle's yaw is defined mod pi: keep the wrist calm
  if (yaw <= -0.5 * kPi) yaw += kPi;
  const Iso3 T_pallet_grasp = tool_down_pose(G, yaw);
  for (const Iso3& T : {T_pallet_grasp, tool_down_pose(G + up, yaw)}) {
    const std::string why = motion_.refusal(T);
    if (!why.empty()) return refuse("grasp " + why);
  }
  const std::uint64_t id = ledger_.issue();
  const Iso3 T_base_grasp = motion_.to_base(T_pallet_grasp);
  const Vec3 flange = (T_base_grasp * cell_.T_flange_tool.inverse()).translation();
  FlowStep s;
  s.kind = StepKind::kChoice;
  s.clock_s = robot_.clock_s();
  s.T_base_tool = T_base_grasp;
  s.detail =
      fmt("grasp %.0f: top centre (%.1f, %.1f) mm", static_cast<double>(id), G.x(), G.y()) +
      fmt(", yaw %.1f deg, case ", rad2deg(yaw)) + name(gcase) +
      fmt("; flange at (%.1f, %.1f, %.1f) mm (base frame)", flange.x(), flange.y(), flange.z());
  s.points_pallet = {c.corner_pallet, G};
  log_.add(std::move(s));
  return Grasp{id, T_base_grasp};
}

std::optional<Iso3> Layer2dFlow::aimed_view(const Vec3& a, const Vec3& b,
                                            const Vec3& normal) const {
  const Vec2 half = 0.5 * cell_.pallet_size_mm + Vec2::Constant(config_.aimed_clearance_mm);
  std::optional<Iso3> best;
  double best_d = 0.0;
  for (const auto& [e, other] : {std::pair{a, b}, std::pair{b, a}}) {
    // A corner at e has its sides along u (this face) and -normal: look along its bisector.
    const Vec3 u = horizontal(other - e);
    const Vec3 out = horizontal(normal - u);
    for (double d = config_.aimed_distance_mm; d <= 1500.0; d += 50.0) {
      const Vec3 s = e + d * out;
      if (std::abs(s.x()) <= half.x() && std::abs(s.y()) <= half.y()) continue;
      Iso3 T = Iso3::Identity();
      T.linear() = rot_z(std::atan2(-out.y(), -out.x()));
      T.translation() = Vec3(s.x(), s.y(), level_z_);
      if (motion_.refusal(T * cell_.T_tool_sensor.inverse()).empty() && (!best || d < best_d)) {
        best = T;
        best_d = d;
      }
      break;
    }
  }
  return best;
}

NextPick Layer2dFlow::next_pick() {
  ledger_.require_none_outstanding();
  if (empty_) return PalletEmpty{};
  if (ledger_.take_failure_limit(config_.max_failures_per_spot)) {
    return intervention(std::to_string(config_.max_failures_per_spot) +
                        " grasps in a row failed: check the box and the gripper");
  }
  std::vector<Vec2> points_sensor;
  int refused = 0;
  // The longest face seen at this level (pallet frame: ends and normal), for the aimed re-view.
  std::optional<std::array<Vec3, 3>> longest;
  // One view: move, scan, detect, verify, grasp. in_area = points in the scanning area.
  const auto look = [&](const Iso3& T_pallet_sensor, const std::string& why,
                        int& in_area) -> std::optional<NextPick> {
    in_area = -1;
    if (!motion_.move_sensor(T_pallet_sensor, why)) return std::nullopt;
    const PolarScan scan = scanner_.scan();
    robot_.dwell(scanner_.scan_time_s());
    const Iso3 T_ps = motion_.T_pallet_sensor();
    const Vec2 half = 0.5 * cell_.pallet_size_mm + Vec2::Constant(config_.area_margin_mm);
    in_area = 0;
    points_sensor.clear();
    for (const Beam& b : scan.beams) {
      if (!b.valid()) continue;
      const Vec2 q = b.point_sensor();
      points_sensor.push_back(q);
      const Vec3 p = T_ps * Vec3(q.x(), q.y(), 0.0);
      in_area += std::abs(p.x()) <= half.x() && std::abs(p.y()) <= half.y();
    }
    motion_.note(StepKind::kScan,
                 fmt("scan at z = %.0f mm: %.0f points in the scanning area", level_z_, in_area),
                 in_area);
    if (in_area == 0) return std::nullopt;
    const auto t0 = std::chrono::steady_clock::now();
    const LayerDetection det = detector_(scan);
    const double perception_s = seconds_since(t0);
    const std::vector<Candidate> candidates = verify(det.corners, points_sensor);
    std::vector<Vec3> corners_pallet;
    for (const auto& c : candidates) corners_pallet.push_back(c.corner_pallet);
    motion_.note(
        StepKind::kDetect,
        fmt("%.0f corners detected, %.0f verified", static_cast<double>(det.corners.size()),
            static_cast<double>(candidates.size())),
        static_cast<int>(candidates.size()), perception_s, std::move(corners_pallet));
    refused += static_cast<int>(det.corners.size());
    for (const LayerFace& f : det.faces) {
      const double length = (f.end - f.start).norm();
      if (length < config_.aimed_min_face_mm ||
          (longest && length <= ((*longest)[1] - (*longest)[0]).norm()))
        continue;
      longest = {T_ps * Vec3(f.start.x(), f.start.y(), 0.0), T_ps * Vec3(f.end.x(), f.end.y(), 0.0),
                 T_ps.linear() * Vec3(f.normal.x(), f.normal.y(), 0.0)};
    }
    for (const Candidate& c : candidates)
      if (std::optional<NextPick> n = grasp(c)) return n;
    return std::nullopt;
  };
  const int views = 1 + static_cast<int>(cell_.review_moves.size());
  while (true) {
    if (level_z_ < 0.0) {
      empty_ = true;
      motion_.note(StepKind::kEmpty, "scan height below the pallet top (H_p): pallet empty");
      return PalletEmpty{};
    }
    refused = 0;
    longest.reset();
    int in_area = 0;
    if (std::optional<NextPick> n = look(scan_pose(level_z_, 0), "layer scan pose", in_area))
      return *n;
    if (in_area < 0) return intervention("layer scan pose refused (see the refusal above)");
    if (in_area == 0) {
      motion_.note(StepKind::kDescend,
                   fmt("no points at z = %.0f mm: layer empty, down by L_h = %.0f mm", level_z_,
                       cell_.layer_height_mm));
      level_z_ -= cell_.layer_height_mm;
      continue;
    }
    for (int view = 1; view < views; ++view) {
      motion_.note(StepKind::kReview, "no verified corner: re-view move " + std::to_string(view));
      if (std::optional<NextPick> n = look(scan_pose(level_z_, view), "re-view pose", in_area))
        return *n;
    }
    std::string aimed;
    if (config_.aimed_review && longest) {
      const std::optional<Iso3> T = aimed_view((*longest)[0], (*longest)[1], (*longest)[2]);
      if (T) {
        motion_.note(StepKind::kReview,
                     "no verified corner: re-view aimed at an end of the longest face seen");
        // A straight move at the layer's height must not cross the pallet: over the heap then.
        const Vec3 from = motion_.T_pallet_sensor().translation(), to = T->translation();
        const Vec2 half = 0.5 * cell_.pallet_size_mm + Vec2::Constant(config_.area_margin_mm);
        bool crosses = false;
        for (int i = 0; i <= 50; ++i) {
          const Vec3 p = from + (i / 50.0) * (to - from);
          crosses = crosses || (std::abs(p.x()) <= half.x() && std::abs(p.y()) <= half.y());
        }
        const double z_safe = cell_.max_heap_height_mm + 2.0 * cell_.approach_mm;
        Iso3 up_here = motion_.T_pallet_sensor(), up_there = *T;
        up_here.translation().z() = up_there.translation().z() = z_safe;
        if (crosses && !(motion_.move_sensor(up_here, "aimed re-view: up over the heap") &&
                         motion_.move_sensor(up_there, "aimed re-view: across above the heap")))
          return intervention("aimed re-view path refused (see the refusal above)");
        if (std::optional<NextPick> n = look(*T, "aimed re-view pose", in_area)) return *n;
        aimed = " and an aimed re-view";
      }
    }
    return intervention(fmt("no verified box corner at z = %.0f mm after %.0f re-view moves",
                            level_z_, static_cast<double>(views - 1)) +
                        aimed + fmt(" (%.0f corners refused)", static_cast<double>(refused)));
  }
}

void Layer2dFlow::report_result(std::uint64_t id, bool ok, std::optional<double> vacuum_kpa) {
  ledger_.close(id, ok);
  motion_.note(StepKind::kResult,
               "grasp " + std::to_string(id) + (ok ? ": picked" : ": failed") +
                   (vacuum_kpa ? fmt(" (vacuum %.1f kPa)", *vacuum_kpa) : std::string()));
}

}  // namespace depal::cell
