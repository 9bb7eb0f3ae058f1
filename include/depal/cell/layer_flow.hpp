#pragma once
// The paper 001 operation flow (section 2.2, figure 2) as a steppable PickService: first scan at
// T_h = Hh_max + H_p - L_h/2 above the ground, descend by L_h until points appear in the scanning
// area, detect corners, test the orientation by vacuum (case A/B), grasp; re-scan after every
// pick; two predefined re-view moves when no corner is found, then a human-intervention request;
// the layer is empty when no points appear, the pallet when the scan height falls below H_p.

#include <functional>
#include <vector>

#include "depal/cell/cell_config.hpp"
#include "depal/cell/cell_motion.hpp"
#include "depal/cell/devices.hpp"
#include "depal/cell/flow_log.hpp"
#include "depal/cell/pick_service.hpp"

namespace depal::cell {

/// A verified 90-degree box corner from one scan line, in the sensor frame (scan plane x, y).
struct LayerCorner {
  Vec2 p_sensor = Vec2::Zero();  ///< corner point (mm)
  Vec2 side_a = Vec2::UnitX();   ///< unit direction from the corner along one side
  Vec2 side_b = Vec2::UnitY();   ///< ... along the other side
  double seen_a_mm = 0.0;        ///< length of side a seen in the scan (0 = unknown)
  double seen_b_mm = 0.0;
};

/// The 2D perception: corners of one scan (issue 2's detector, adapted).
using LayerDetector = std::function<std::vector<LayerCorner>(const PolarScan&)>;

struct Layer2dFlowConfig {
  double area_margin_mm = 30.0;  ///< scanning area = pallet footprint grown by this
  /// A box footprint (either case) may overhang the pallet by at most this before it is refused.
  double footprint_margin_mm = 40.0;
  /// A side seen longer than W + this is the L side: case B without the vacuum test.
  double side_evidence_mm = 25.0;
  int max_failures_per_spot = 2;  ///< failed grasps in a row before asking for help
};

class Layer2dFlow : public PickService {
 public:
  Layer2dFlow(const CellConfig& cell, const Layer2dFlowConfig& config, Robot& robot,
              Gripper& gripper, LineScanner& scanner, LayerDetector detector);

  NextPick next_pick() override;
  void report_result(std::uint64_t id, bool ok, std::optional<double> vacuum_kpa) override;
  PickCounters status() const override { return counters_; }

  const FlowLog& log() const { return log_; }
  /// Sensor pose (pallet frame) of the layer scan at scan-plane height z, view 0 = the scan
  /// pose, 1.. = the predefined re-view moves.
  Iso3 scan_pose(double z_pallet, int view) const;
  /// Scan-plane height (pallet frame) of the first scan: Hh_max - L_h / 2, i.e. eq. (1).
  double first_scan_height() const;
  double scan_height() const { return level_z_; }

 private:
  struct Candidate {
    Vec3 corner, x_c, y_c;  ///< pallet frame; x_c is the side hypothesised to be L (case B)
    double seen_x = 0.0;
  };
  std::vector<Candidate> verify(const std::vector<LayerCorner>& corners, const Iso3& T_ps);
  NextPick grasp(const Candidate& c);
  NextPick intervention(std::string reason);

  CellConfig cell_;
  Layer2dFlowConfig config_;
  Robot& robot_;
  Gripper& gripper_;
  LineScanner& scanner_;
  LayerDetector detector_;
  FlowLog log_;
  CellMotion motion_;
  PickCounters counters_;
  double level_z_;
  bool empty_ = false;
  std::uint64_t next_id_ = 1;
  std::optional<std::uint64_t> outstanding_;
  int failures_in_a_row_ = 0;
};

}  // namespace depal::cell
