#pragma once
// The paper 001 operation flow (section 2.2, figure 2) as a steppable PickService: first scan at
// T_h = Hh_max + H_p - L_h/2 above the ground, descend by L_h until points appear in the scanning
// area, detect corners, test the orientation by vacuum (case A/B), grasp; re-scan after every
// pick; two predefined re-view moves when no corner is found, then a human-intervention request;
// the layer is empty when no points appear, the pallet when the scan height falls below H_p.
//
// The grasp of a corner is algo::plan_grasp (corner frame ^S T_C, case A/B points, test point)
// taken through the frame chain of the scan pose: ^P X_G = ^P T_T * ^T T_S * ^S T_C * ^C X_G
// (eq. 2, then the tool pose at the scan in the pallet frame, from the robot's pose and
// T_base_pallet). Verification before any motion: a box of the layer size must fit on the pallet
// at the corner in one of the cases, and the scan must not see through the box's footprint in
// the case taken.

#include <array>
#include <functional>
#include <vector>

#include "depal/algorithms/corners.hpp"
#include "depal/algorithms/grasp2d.hpp"
#include "depal/cell/cell_config.hpp"
#include "depal/cell/cell_motion.hpp"
#include "depal/cell/devices.hpp"
#include "depal/cell/flow_log.hpp"
#include "depal/cell/pick_service.hpp"

namespace depal::cell {

/// A straight face seen in a scan line, sensor frame (mm): end points and the unit normal toward
/// the sensor.
struct LayerFace {
  Vec2 start = Vec2::Zero(), end = Vec2::Zero(), normal = Vec2::UnitX();
};

/// What the 2D perception reports on one scan line, in the sensor frame: the convex 90-degree
/// box corners (the flow uses each corner's position and side directions; seen side lengths are
/// not used, see Layer2dFlowConfig) and the faces it segmented (for the aimed re-view).
struct LayerDetection {
  std::vector<algo::Corner> corners;
  std::vector<LayerFace> faces;
};

/// The real detector: cell::make_layer_detector; ground truth: sim::oracle_layer_detector.
using LayerDetector = std::function<LayerDetection(const PolarScan&)>;

struct Layer2dFlowConfig {
  double area_margin_mm = 30.0;  ///< scanning area = pallet footprint grown by this
  /// A box footprint may overhang the pallet by at most this (mm); a corner where neither case
  /// fits is refused.
  double footprint_margin_mm = 40.0;
  /// A case is refuted when at least see_through_points scan points lie inside its box
  /// footprint shrunk by see_through_margin_mm (mm): the box would hide them.
  double see_through_margin_mm = 30.0;
  int see_through_points = 3;
  /// Vacuum test reading (kPa below ambient) at or below this = leaking = case A; sealed (case B)
  /// is at or above the gripper's vacuum_threshold_kpa; in between the corner is refused.
  double leaking_max_kpa = 15.0;
  int max_failures_per_spot = 2;  ///< failed grasps in a row before asking for help
  /// After the predefined re-view moves (not in the paper): one more view aimed along the outward
  /// bisector of an end of the longest face seen at this level (>= aimed_min_face_mm), from
  /// aimed_distance_mm or farther so that the sensor stays aimed_clearance_mm outside the
  /// pallet; a box corner there is then seen with both faces at about 45 deg incidence.
  bool aimed_review = true;
  double aimed_min_face_mm = 100.0;
  double aimed_distance_mm = 450.0;
  double aimed_clearance_mm = 200.0;
  // The seen side lengths never settle the case (algo::GraspPlan::known_case is not used): with
  // the gaps of a tight layer (1-3 mm, below the LMS200's 10 mm resolution) a side runs on over
  // the neighbours in its row, so a side seen longer than W may be two W sides.
};

class Layer2dFlow : public PickService {
 public:
  Layer2dFlow(const CellConfig& cell, const Layer2dFlowConfig& config, Robot& robot,
              Gripper& gripper, LineScanner& scanner, LayerDetector detector);

  NextPick next_pick() override;
  void report_result(std::uint64_t id, bool ok, std::optional<double> vacuum_kpa) override;
  PickCounters status() const override { return ledger_.counters(); }

  const FlowLog& log() const { return log_; }
  /// Sensor pose (pallet frame) of the layer scan at scan-plane height z, view 0 = the scan
  /// pose, 1.. = the predefined re-view moves.
  Iso3 scan_pose(double z_pallet, int view) const;
  /// Scan-plane height (pallet frame) of the first scan: Hh_max - L_h / 2, i.e. eq. (1).
  double first_scan_height() const;
  double scan_height() const { return level_z_; }

 private:
  /// A detected corner with its grasp plan and the cases the scan and the pallet allow.
  struct Candidate {
    algo::GraspPlan plan;
    Iso3 T_pallet_tool_scan = Iso3::Identity();  ///< tool pose at the scan (pallet frame), eq. 2
    Vec3 corner_pallet;
    std::array<bool, 2> case_possible{};  ///< [A, B]: not refuted by the scan
  };
  std::vector<Candidate> verify(const std::vector<algo::Corner>& corners,
                                const std::vector<Vec2>& points_sensor);
  /// The aimed re-view's sensor pose (pallet frame) for a face (pallet frame), if one is
  /// outside the pallet and reachable.
  std::optional<Iso3> aimed_view(const Vec3& a, const Vec3& b, const Vec3& normal) const;
  /// A Grasp, or nullopt when this candidate was refused (logged with the reason).
  std::optional<NextPick> grasp(const Candidate& c);
  NextPick intervention(std::string reason);

  CellConfig cell_;
  Layer2dFlowConfig config_;
  Robot& robot_;
  Gripper& gripper_;
  LineScanner& scanner_;
  LayerDetector detector_;
  FlowLog log_;
  CellMotion motion_;
  GraspLedger ledger_;
  double level_z_;
  bool empty_ = false;
};

}  // namespace depal::cell
