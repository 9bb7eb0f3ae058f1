#include "depal/cell/sweep_flow.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <stdexcept>

#include "depal/geometry/box.hpp"
#include "depal/geometry/box_overlap.hpp"
#include "depal/geometry/pose.hpp"

namespace depal::cell {

namespace {

std::string fmt(const char* f, double a, double b = 0.0, double c = 0.0) {
  char buf[200];
  std::snprintf(buf, sizeof buf, f, a, b, c);
  return buf;
}

/// The two detected boxes come within `gap` of each other (separating-axis distance).
bool boxes_near(const BoxDetection& a, const BoxDetection& b, double gap) {
  return sat_separation(OrientedBox{a.T_pallet_box, a.size_mm},
                        OrientedBox{b.T_pallet_box, b.size_mm}) < gap;
}

}  // namespace

TopFace top_face(const Iso3& T, const Vec3& size_mm) {
  const Mat3 R = T.linear();
  int k = 0;
  for (int j = 1; j < 3; ++j)
    if (std::abs(R(2, j)) > std::abs(R(2, k))) k = j;
  const double sign = R(2, k) >= 0.0 ? 1.0 : -1.0;
  TopFace f;
  f.normal = sign * R.col(k);
  f.centre = T.translation() + 0.5 * size_mm(k) * f.normal;
  const int i = (k + 1) % 3, j = (k + 2) % 3;
  const int lo = size_mm(i) >= size_mm(j) ? i : j, sh = lo == i ? j : i;
  f.long_axis = R.col(lo);
  f.long_mm = size_mm(lo);
  f.short_mm = size_mm(sh);
  return f;
}

Sweep3dFlow::Sweep3dFlow(const CellConfig& cell, const Sweep3dFlowConfig& config, Robot& robot,
                         Gripper& gripper, SweepScanner& scanner, SweepDetector detector)
    : cell_(cell),
      config_(config),
      robot_(robot),
      gripper_(gripper),
      scanner_(scanner),
      detector_(std::move(detector)),
      motion_(cell_, robot_, log_) {
  cell_.validate();
  if (config_.view_angles_deg.empty())
    throw std::invalid_argument("sweep3d flow: no view directions (view_angles_deg is empty)");
}

Vec3 Sweep3dFlow::view_motion(int view) const {
  const double a = deg2rad(config_.view_angles_deg.at(static_cast<size_t>(view)));
  return Vec3(std::cos(a), std::sin(a), 0.0);
}

Iso3 Sweep3dFlow::path_start(const Vec3& motion, const Vec2& over, double height) const {
  Iso3 T = Iso3::Identity();
  T.linear().col(0) = -Vec3::UnitZ();  // beam at 0 deg looks straight down
  T.linear().col(2) = motion;
  T.linear().col(1) = T.linear().col(2).cross(T.linear().col(0));
  const Vec2 m = motion.head<2>();
  const Vec2 side = over - over.dot(m) * m;  // the path passes over `over`
  T.translation().head<2>() = side - 0.5 * path_length(motion) * m;
  T.translation().z() = height;
  return T;
}

double Sweep3dFlow::path_length(const Vec3& m) const {
  return std::abs(m.x()) * cell_.pallet_size_mm.x() + std::abs(m.y()) * cell_.pallet_size_mm.y() +
         2.0 * config_.sweep_margin_mm;
}

Iso3 Sweep3dFlow::sweep_start(int view) const {
  return path_start(view_motion(view), Vec2::Zero(), cell_.sweep_height_mm);
}

double Sweep3dFlow::sweep_length(int view) const {
  return path_length(view_motion(view));
}

NextPick Sweep3dFlow::intervention(std::string reason) {
  ledger_.count_intervention();
  motion_.note(StepKind::kIntervention, reason);
  return HumanIntervention{std::move(reason)};
}

bool Sweep3dFlow::sweep_and_detect(const Iso3& start) {
  const double length = path_length(start.linear().col(2));
  Iso3 end = start;
  end.translation() += length * start.linear().col(2);
  if (!motion_.move_sensor(start, "sweep start")) return false;
  const OrganizedCloud cloud = scanner_.sweep(length, cell_.sweep_step_mm);
  // The sweep itself runs at the scanning speed, not the robot's maximum.
  robot_.dwell(length / cell_.sweep_speed_mm_s);
  if (!motion_.move_sensor(end, "sweep end")) return false;
  load_points_ = 0;
  image_load_.clear();
  const Vec2 half = 0.5 * cell_.pallet_size_mm - Vec2::Constant(config_.occupied_inset_mm);
  for (const Vec3& p : cloud.points_mm) {
    if (!OrganizedCloud::valid(p) || p.z() <= config_.occupied_height_mm) continue;
    image_load_.push_back(p);
    load_points_ += std::abs(p.x()) <= half.x() && std::abs(p.y()) <= half.y();
  }
  motion_.note(StepKind::kScan,
               fmt("sweep of %.0f lines: %.0f points above the pallet", cloud.height, load_points_),
               load_points_);
  const auto t0 = std::chrono::steady_clock::now();
  std::vector<BoxDetection> all = detector_(cloud, SweepView{start, length});
  const double perception_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  detections_.clear();
  std::vector<Vec3> centres_pallet;
  int verified = 0;
  for (const BoxDetection& d : all) {
    if (!d.verified && (!config_.joint_probes || d.probe_points_pallet.empty())) continue;
    detections_.push_back(d);
    verified += d.verified;
    if (d.verified) centres_pallet.push_back(d.T_pallet_box.translation());
  }
  image_boxes_ = detections_;
  motion_.note(StepKind::kDetect,
               fmt("%.0f boxes detected, %.0f verified, ", static_cast<double>(all.size()),
                   static_cast<double>(verified)) +
                   fmt("%.0f more if a joint probe rules out touching boxes",
                       static_cast<double>(detections_.size()) - verified),
               verified, perception_s, std::move(centres_pallet));
  image_valid_ = true;
  return true;
}

Sweep3dFlow::Choice Sweep3dFlow::choose(bool probe_candidates) {
  Choice best;
  double best_z = -1e300;
  for (size_t i = 0; i < detections_.size(); ++i) {
    const BoxDetection& d = detections_[i];
    if (d.verified == probe_candidates) continue;
    const TopFace f = top_face(d.T_pallet_box, d.size_mm);
    const double tilt = std::acos(std::clamp(f.normal.z(), -1.0, 1.0));
    std::string why;
    if (std::any_of(leaking_faces_.begin(), leaking_faces_.end(),
                    [&](const Vec3& c) { return (c - f.centre).norm() < 30.0; }))
      why = "a joint probe of this face leaked: touching boxes";
    else if (!d.free)
      why = "the detector sees something above it: " + d.not_free_reason;
    else if (rad2deg(tilt) > config_.max_face_tilt_deg)
      why = fmt("top face tilted %.1f deg > %.1f deg", rad2deg(tilt), config_.max_face_tilt_deg);
    else if (f.short_mm < cell_.gripper.cup_size_mm)
      why = fmt("top face %.0f mm narrower than the %.0f mm cup", f.short_mm,
                cell_.gripper.cup_size_mm);
    // Another detection reaching above this top face over its footprint is resting on it.
    for (size_t j = 0; j < detections_.size() && why.empty(); ++j) {
      if (j == i) continue;
      const TopFace g = top_face(detections_[j].T_pallet_box, detections_[j].size_mm);
      if (g.centre.z() > f.centre.z() + 5.0 && boxes_near(d, detections_[j], 5.0))
        why = "another detected box lies on it";
    }
    if (why.empty())
      if (const int n = unexplained_load_beside(i, f); n > 0)
        why =
            fmt("%.0f image points more than %.0f mm above its top within %.0f mm of its edge, "
                "of no detected box: a box the detector missed may rest on it",
                n, config_.neighbour_above_mm, config_.neighbour_band_mm);
    Iso3 T = Iso3::Identity();
    if (why.empty()) {
      // Tool z against the face normal, tool x along the face's long side.
      const Vec3 z = -f.normal;
      const Vec3 x = (f.long_axis - f.long_axis.dot(z) * z).normalized();
      T.linear().col(0) = x;
      T.linear().col(1) = z.cross(x);
      T.linear().col(2) = z;
      T.translation() = f.centre;
      Iso3 above = T;
      above.translation() += cell_.approach_mm * f.normal;
      why = motion_.refusal(T);
      if (why.empty()) why = motion_.refusal(above);
    }
    if (!why.empty()) {
      motion_.note(
          StepKind::kRefuse,
          fmt("box at (%.0f, %.0f, %.0f) mm not grasped: ", d.T_pallet_box.translation().x(),
              d.T_pallet_box.translation().y(), d.T_pallet_box.translation().z()) +
              why);
      continue;
    }
    if (f.centre.z() > best_z) {
      best_z = f.centre.z();
      best.index = static_cast<int>(i);
      best.T_pallet_grasp = T;
    }
  }
  return best;
}

int Sweep3dFlow::unexplained_load_beside(size_t index, const TopFace& f) const {
  const BoxDetection& d = detections_[index];
  const Vec3 across = f.normal.cross(f.long_axis).normalized();
  const Vec2 half(0.5 * f.long_mm, 0.5 * f.short_mm);
  const Vec2 outer = half + Vec2::Constant(config_.neighbour_band_mm);
  int n = 0;
  for (const Vec3& p : image_load_) {
    const Vec3 q = p - f.centre;
    if (q.dot(f.normal) <= config_.neighbour_above_mm) continue;
    const Vec2 at(std::abs(q.dot(f.long_axis)), std::abs(q.dot(across)));
    if (at.x() > outer.x() || at.y() > outer.y() || (at.x() <= half.x() && at.y() <= half.y()))
      continue;
    const bool explained =
        std::any_of(image_boxes_.begin(), image_boxes_.end(), [&](const BoxDetection& b) {
          return !(b.T_pallet_box.isApprox(d.T_pallet_box) && b.size_mm == d.size_mm) &&
                 OrientedBox{b.T_pallet_box, b.size_mm}.contains(p, 15.0);
        });
    n += !explained;
  }
  return n >= config_.neighbour_min_points ? n : 0;
}

bool Sweep3dFlow::joint_probe(const Choice& c) {
  const BoxDetection& d = detections_[static_cast<size_t>(c.index)];
  const Vec3 up = -c.T_pallet_grasp.linear().col(2);
  const double threshold = cell_.gripper.vacuum_threshold_kpa;
  for (const Vec3& p : d.probe_points_pallet) {
    Iso3 touch = c.T_pallet_grasp;
    touch.translation() = p;
    Iso3 above = touch;
    above.translation() += cell_.approach_mm * up;
    if (!motion_.move_tool(above, "joint probe: above") ||
        !motion_.move_tool(touch, "joint probe: touch"))
      return false;
    robot_.dwell(cell_.gripper.touch_s);
    const double vac = gripper_.vacuum_kpa();
    const bool sealed = vac >= threshold;
    motion_.move_tool(above, "joint probe: retreat");
    motion_.note(StepKind::kTest,
                 fmt("joint probe at (%.0f, %.0f, %.0f) mm: ", p.x(), p.y(), p.z()) +
                     fmt("vacuum %.1f kPa (sealed >= %.1f kPa): ", vac, threshold) +
                     (sealed ? "no joint under the cup"
                             : "leaking: a joint between touching boxes, not one box"));
    if (!sealed) return false;
  }
  return true;
}

Sweep3dFlow::Choice Sweep3dFlow::choose_or_probe() {
  Choice c = choose(false);
  while (c.index < 0 && config_.joint_probes) {
    c = choose(true);
    if (c.index < 0 || joint_probe(c)) break;
    leaking_faces_.push_back(c.T_pallet_grasp.translation());
    detections_.erase(detections_.begin() + c.index);
    c = Choice{};
  }
  return c;
}

NextPick Sweep3dFlow::next_pick() {
  ledger_.require_none_outstanding();
  if (empty_) return PalletEmpty{};
  if (ledger_.take_failure_limit(config_.max_failures_in_a_row)) {
    image_valid_ = false;
    return intervention(std::to_string(config_.max_failures_in_a_row) +
                        " grasps in a row failed: check the boxes and the gripper");
  }
  // The re-used image first, if any; else (or when nothing in it is graspable) sweep, and while
  // load shows but no box is verified and graspable, sweep again in the other directions, then
  // ask for help.
  Choice c;
  if (image_valid_ && !detections_.empty()) c = choose_or_probe();
  const int views = static_cast<int>(config_.view_angles_deg.size());
  const int aimed = static_cast<int>(config_.aimed_view_angles_deg.size());
  int verified_sweeps = 0;
  Vec2 load_centre = Vec2::Zero();
  for (int n = 0; c.index < 0; ++n) {
    if (n >= views + aimed) {
      image_valid_ = false;
      const std::string sweeps =
          fmt("%.0f sweeps (every view direction, %.0f over the load)", views + aimed, aimed);
      std::string why =
          verified_sweeps > 0
              ? "verified boxes but none graspable in " + sweeps + "; see the refusals above"
              : fmt("%.0f points above the pallet but no verified box in ", load_points_) + sweeps;
      if (!leaking_faces_.empty())
        why +=
            fmt("; %.0f faces the detector could not tell from touching boxes leaked at the "
                "joint probe: touching boxes it cannot separate",
                static_cast<double>(leaking_faces_.size()));
      return intervention(std::move(why));
    }
    Iso3 start;
    std::string what;
    if (n < views) {
      const int view = (first_view_ + n) % views;
      start = sweep_start(view);
      what = fmt("re-view sweep %.0f at %.0f deg", n,
                 config_.view_angles_deg[static_cast<size_t>(view)]);
    } else {
      // The path over the centre of the load the last image showed (the pallet-centred views
      // see a load near the pallet's edge only obliquely).
      if (n == views) {
        Vec2 sum = Vec2::Zero();
        for (const Vec3& p : image_load_) sum += p.head<2>();
        if (!image_load_.empty()) load_centre = sum / static_cast<double>(image_load_.size());
      }
      const double a = deg2rad(config_.aimed_view_angles_deg[static_cast<size_t>(n - views)]);
      const double height =
          config_.aimed_height_mm > 0.0 ? config_.aimed_height_mm : cell_.sweep_height_mm;
      start = path_start(Vec3(std::cos(a), std::sin(a), 0.0), load_centre, height);
      what = fmt("re-view sweep %.0f over the load at (%.0f, ", n, load_centre.x()) +
             fmt("%.0f) mm at %.0f deg", load_centre.y(), rad2deg(a));
    }
    if (n > 0) motion_.note(StepKind::kReview, "no graspable verified box: " + what);
    if (!sweep_and_detect(start))
      return intervention("sweep poses refused (see the refusal above)");
    if (detections_.empty() && load_points_ < config_.occupied_min_points) {
      empty_ = true;
      image_valid_ = false;
      motion_.note(StepKind::kEmpty, "no points above the pallet: pallet empty");
      return PalletEmpty{};
    }
    if (detections_.empty()) continue;
    verified_sweeps += std::any_of(detections_.begin(), detections_.end(),
                                   [](const BoxDetection& d) { return d.verified; });
    c = choose_or_probe();
    if (c.index >= 0 && n < views) first_view_ = (first_view_ + n) % views;
  }
  const std::uint64_t id = ledger_.issue();
  outstanding_index_ = c.index;
  FlowStep s;
  s.kind = StepKind::kChoice;
  s.clock_s = robot_.clock_s();
  s.T_base_tool = motion_.to_base(c.T_pallet_grasp);
  const Vec3 g = c.T_pallet_grasp.translation();
  const BoxDetection& chosen = detections_[static_cast<size_t>(c.index)];
  s.detail = fmt("grasp %.0f: highest graspable top face at (%.1f, %.1f, ", static_cast<double>(id),
                 g.x(), g.y()) +
             fmt("%.1f) mm, model '", g.z()) + chosen.model + "'" +
             (chosen.verified ? std::string()
                              : " (verified by the detector but for touching boxes, which the "
                                "joint probe ruled out)");
  s.points_pallet = {g};
  log_.add(std::move(s));
  return Grasp{id, motion_.to_base(c.T_pallet_grasp)};
}

void Sweep3dFlow::report_result(std::uint64_t id, bool ok, std::optional<double> vacuum_kpa) {
  ledger_.close(id, ok);
  const BoxDetection picked = detections_[static_cast<size_t>(outstanding_index_)];
  std::string detail = "grasp " + std::to_string(id) + (ok ? ": picked" : ": failed") +
                       (vacuum_kpa ? fmt(" (vacuum %.1f kPa)", *vacuum_kpa) : std::string());
  if (!ok) {
    image_valid_ = false;
    detail += "; re-sweep";
  } else {
    leaking_faces_.clear();  // the scene changed: faces that leaked may be probed again
    detections_.erase(detections_.begin() + outstanding_index_);
    // Re-use the image only when the pick cannot have changed what the others look like: the
    // box stood on the pallet itself (so it hid nothing beneath it) and came no closer than
    // the clearance to any other detected box.
    double bottom = 1e300;
    for (const Vec3& c : OrientedBox{picked.T_pallet_box, picked.size_mm}.corners_world())
      bottom = std::min(bottom, c.z());
    bool disturbed = false;
    for (const BoxDetection& d : detections_)
      disturbed = disturbed || boxes_near(picked, d, config_.clearance_mm);
    if (detections_.empty()) {
      image_valid_ = false;
      detail += "; image used up: re-sweep";
    } else if (bottom > config_.on_pallet_mm) {
      image_valid_ = false;
      detail +=
          fmt("; it stood %.0f mm above the pallet and may have hidden boxes: re-sweep", bottom);
    } else if (disturbed) {
      image_valid_ = false;
      detail += "; it stood near other boxes: re-sweep";
    } else {
      detail += "; it stood on the pallet clear of the other boxes: the image is re-used";
    }
  }
  outstanding_index_ = -1;
  motion_.note(StepKind::kResult, detail);
}

}  // namespace depal::cell
