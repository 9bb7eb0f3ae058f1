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
  /// Passed the detector's verification: only these, and those the cell's vacuum probe verifies
  /// (probe_points_pallet), are acted on.
  bool verified = false;
  /// Not verified (verified == false), though every other test of the detector passed, because
  /// touching boxes could make its grasp face: where their joints would run on the face (pallet
  /// frame, cell::joint_probe_points). The cell grasps it only after the cup sealed at each.
  std::vector<Vec3> probe_points_pallet;
  /// The detector saw nothing above the grasp face (no occluding points in front of it); a
  /// covered box is never grasped, whatever else lies on it.
  bool free = true;
  std::string not_free_reason;  ///< the detector's why, when !free
  double score = 0.0;
};

/// The sweep an image came from, as the cell believes it (pallet frame, the commanded poses
/// through the calibrated mount): the sensor pose at the first scan line, from which the sensor
/// moved length_mm along its z axis. The detector's ray tests need it: the ray to a point starts
/// on this path, in the scan plane through the point.
struct SweepView {
  Iso3 T_pallet_sensor_start = Iso3::Identity();
  double length_mm = 0.0;
  Vec3 motion() const { return T_pallet_sensor_start.linear().col(2); }
};

using SweepDetector = std::function<std::vector<BoxDetection>(const OrganizedCloud& cloud_pallet,
                                                              const SweepView& view)>;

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
  /// Sweep directions (deg from the pallet's +x, in its x-y plane, through its centre) tried in
  /// turn while load shows but no box is verified, before asking for help: the paper's sweep
  /// along the length, then across it, along the two diagonals and the four directions between.
  /// The detector sees a box differently from each (which sides its scan lines cross, where the
  /// occlusion shadows fall, whether a joint between touching boxes runs within 30 deg of the
  /// motion, which it needs to rule one out). After a pick the view that last found boxes goes
  /// first.
  std::vector<double> view_angles_deg{0.0, 90.0, 45.0, -45.0, 22.5, -67.5, 67.5, -22.5};
  /// When no verified box is graspable, a box the detector refused only because touching boxes
  /// could make its face (BoxDetection::probe_points_pallet) is tested with the cup before more
  /// re-views: touched at each point where their joints would run, grasped only when the vacuum
  /// reaches the gripper's seal threshold at all (a joint under the cup leaks). false: never.
  bool joint_probes = true;
  /// Then sweeps in these directions (deg from the pallet's +x) with the path over the centre of
  /// the load the last image showed (its points above the pallet), at aimed_height_mm above the
  /// pallet top (0: the cell's sweep height): the pallet-centred views see a load near the
  /// pallet's edge only obliquely. Empty: none.
  std::vector<double> aimed_view_angles_deg{0.0, 90.0};
  double aimed_height_mm = 0.0;
  /// A box may carry a box the detector missed: image points more than neighbour_above_mm above
  /// its top face's plane, within neighbour_band_mm outside the face's outline and not inside a
  /// detected box (grown by 15 mm), at least neighbour_min_points of them, refuse it (something
  /// higher stands right at its edge and may rest on it; the re-views may verify that box).
  double neighbour_band_mm = 30.0;
  double neighbour_above_mm = 20.0;
  int neighbour_min_points = 10;
};

/// Top-face centre, outward normal and the long horizontal axis of a detected box (pallet frame)
/// and the face's edge lengths (long, short).
struct TopFace {
  Vec3 centre, normal, long_axis;
  double long_mm = 0.0, short_mm = 0.0;
};
TopFace top_face(const Iso3& T_pallet_box, const Vec3& size_mm);

class Sweep3dFlow : public PickService {
 public:
  Sweep3dFlow(const CellConfig& cell, const Sweep3dFlowConfig& config, Robot& robot,
              Gripper& gripper, SweepScanner& scanner, SweepDetector detector);

  NextPick next_pick() override;
  void report_result(std::uint64_t id, bool ok, std::optional<double> vacuum_kpa) override;
  PickCounters status() const override { return ledger_.counters(); }
  const FlowLog& log() const { return log_; }
  /// Sensor pose (pallet frame) at the start of sweep `view` (index into view_angles_deg):
  /// x_s down, z_s (the motion) at the view's angle, the path over the pallet centre, starting
  /// sweep_margin_mm before the pallet's extent along the motion.
  Iso3 sweep_start(int view = 0) const;
  /// The pallet's extent along the view's motion plus the margins at both ends.
  double sweep_length(int view = 0) const;

 private:
  struct Choice {
    int index = -1;
    Iso3 T_pallet_grasp = Iso3::Identity();
  };
  Vec3 view_motion(int view) const;
  /// Sensor pose at the start of a sweep along `motion` whose path passes over `over` (pallet
  /// x-y) at `height` above the pallet top, covering the pallet along the motion.
  Iso3 path_start(const Vec3& motion, const Vec2& over, double height) const;
  double path_length(const Vec3& motion) const;
  bool sweep_and_detect(const Iso3& start);
  /// The highest graspable verified detection (probe_candidates: the highest graspable one that
  /// needs the joint probe instead).
  Choice choose(bool probe_candidates);
  /// choose(false), else each probe candidate in turn until one passes the joint probe.
  Choice choose_or_probe();
  /// Touches the face of the chosen candidate at its probe points; true when it sealed at all.
  bool joint_probe(const Choice& c);
  /// Image points that make detections_[index] refused by the neighbour rule (config), 0 = none.
  int unexplained_load_beside(size_t index, const TopFace& face) const;
  NextPick intervention(std::string reason);

  CellConfig cell_;
  Sweep3dFlowConfig config_;
  Robot& robot_;
  Gripper& gripper_;
  SweepScanner& scanner_;
  SweepDetector detector_;
  FlowLog log_;
  CellMotion motion_;
  GraspLedger ledger_;
  /// Current image's verified boxes and probe candidates, not yet picked.
  std::vector<BoxDetection> detections_;
  std::vector<BoxDetection> image_boxes_;  ///< all the image's detections, picked ones included
  std::vector<Vec3> image_load_;           ///< the image's points above the pallet (pallet frame)
  /// Top-face centres (pallet frame) where a joint probe leaked since the last pick: touching
  /// boxes, not probed again until something is lifted.
  std::vector<Vec3> leaking_faces_;
  int load_points_ = 0;  ///< points above the pallet in the current image
  bool image_valid_ = false;
  bool empty_ = false;
  int outstanding_index_ = -1;
  int first_view_ = 0;  ///< the view whose sweep last found verified boxes
};

}  // namespace depal::cell
