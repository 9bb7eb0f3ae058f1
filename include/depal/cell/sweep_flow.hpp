#pragma once
// The paper 000 operation (figure 1) as a steppable PickService: sweep the sensor along the
// pallet, detect boxes in the range image, pick the best graspable one (the highest verified top
// face that fits the cup), and re-sweep after every pick unless the pick cannot have disturbed
// or uncovered anything (it stood on the pallet, clear of the others: then the remaining
// detections are re-used, and the log says so), until the pallet is empty or the flow needs a
// human.

#include <functional>
#include <string>
#include <vector>

#include "depal/cell/cell_config.hpp"
#include "depal/cell/cell_motion.hpp"
#include "depal/cell/devices.hpp"
#include "depal/cell/flow_log.hpp"
#include "depal/cell/pick_service.hpp"

namespace depal::cell {

/// A box found in the range image (issue 3's detector, adapted), pallet frame.
struct BoxDetection {
  Iso3 T_pallet_box = Iso3::Identity();  ///< box centre and axes
  Vec3 size_mm = Vec3::Zero();           ///< full edge lengths along the box axes
  std::string model;
  bool verified = false;  ///< passed the detector's verification: only these are acted on
  double score = 0.0;
};

using SweepDetector = std::function<std::vector<BoxDetection>(const OrganizedCloud& cloud_pallet)>;

struct Sweep3dFlowConfig {
  double max_face_tilt_deg = 15.0;  ///< top faces tilted more are not grasped
  double clearance_mm = 20.0;       ///< boxes this close may have been moved: re-sweep after a pick
  /// A picked box whose bottom was higher than this above the pallet may have hidden others
  /// beneath it: re-sweep after it.
  double on_pallet_mm = 15.0;
  /// Points this far above the pallet top and this far inside its edges count as load (clear of
  /// noise and of the mixed pixels along the pallet's edges)...
  double occupied_height_mm = 30.0;
  double occupied_inset_mm = 30.0;
  int occupied_min_points = 20;    ///< ... and fewer of them than this is an empty pallet
  double sweep_margin_mm = 100.0;  ///< the sweep starts/ends this far beyond the pallet ends
  int max_failures_in_a_row = 2;
  int review_sweeps = 1;  ///< extra sweeps when load shows but no box is verified
};

class Sweep3dFlow : public PickService {
 public:
  Sweep3dFlow(const CellConfig& cell, const Sweep3dFlowConfig& config, Robot& robot,
              SweepScanner& scanner, SweepDetector detector);

  NextPick next_pick() override;
  void report_result(std::uint64_t id, bool ok, std::optional<double> vacuum_kpa) override;
  PickCounters status() const override { return counters_; }
  const FlowLog& log() const { return log_; }
  /// Sensor pose (pallet frame) at the start of sweep `view`: x_s down, z_s along +x (even
  /// views, the paper's sweep along the length) or +y (odd views: re-view sweeps across).
  Iso3 sweep_start(int view = 0) const;
  double sweep_length(int view = 0) const;

 private:
  struct Choice {
    int index = -1;
    Iso3 T_pallet_grasp = Iso3::Identity();
  };
  bool sweep_and_detect(int view);
  Choice choose();
  NextPick intervention(std::string reason);

  CellConfig cell_;
  Sweep3dFlowConfig config_;
  Robot& robot_;
  SweepScanner& scanner_;
  SweepDetector detector_;
  FlowLog log_;
  CellMotion motion_;
  PickCounters counters_;
  std::vector<BoxDetection> detections_;  ///< current image's verified, not yet picked boxes
  int load_points_ = 0;                   ///< points above the pallet in the current image
  bool image_valid_ = false;
  bool empty_ = false;
  std::uint64_t next_id_ = 1;
  std::optional<std::uint64_t> outstanding_;
  int outstanding_index_ = -1;
  int failures_in_a_row_ = 0;
};

/// Top-face centre, outward normal and the long horizontal axis of a detected box (pallet frame)
/// and the face's edge lengths (long, short).
struct TopFace {
  Vec3 centre, normal, long_axis;
  double long_mm = 0.0, short_mm = 0.0;
};
TopFace top_face(const Iso3& T_pallet_box, const Vec3& size_mm);

}  // namespace depal::cell
