#pragma once
// The bars, measured in simulation: many random pallets unloaded (every box out, no box
// lifted from under another, grasps on the top-face centre, interventions explained, throughput),
// the calibration bar, and the paper 001 Table 3 experiment with the calibration error included.

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "depal/sim/run_pallet.hpp"

namespace depal::sim {

/// Why a box is still on the pallet, from the final scene and the detector's results of the
/// sweeps of that scene (SimCell::sweeps_of_scene).
struct LeftBox {
  int index = -1;  ///< into Scene::boxes
  /// "under_another_box"; "verified_not_grasped" (the detector verified it, the cell refused
  /// it); else sim::miss_reason's "no_edge_lines", "no_vertex", "no_hypothesis",
  /// "rejected_<test>", "verified_off_pose" for the view in which it got furthest;
  /// "no_detector_record" when the perception reports no results (oracle).
  std::string reason;
  std::string detail;  ///< one line: the box, the view, the evidence
};

std::vector<LeftBox> explain_left_boxes(const SimCell& cell);

struct PalletEval {
  int pallets = 0, boxes = 0, picked = 0, failed = 0, left = 0;
  int pallets_cleared = 0;     ///< pallets with every box unloaded
  int held_down_attempts = 0;  ///< grasps refused because another box lay on the target
  int off_face_grasps = 0;     ///< lifted boxes whose grasp was > 15 mm off the top centre
  double offset_mean_mm = 0.0, offset_max_mm = 0.0;  ///< grasp to top-face centre, lifted boxes
  double yaw_error_mean_deg = 0.0, yaw_error_max_deg = 0.0;
  int interventions = 0;
  std::map<std::string, int> intervention_reasons;  ///< by kind (numbers shown as N)
  std::map<std::string, int> left_reasons;          ///< boxes left, by LeftBox::reason
  std::vector<std::string> left_details;            ///< "seed S box I: reason: detail" each
  int sweeps = 0;               ///< sweep3d: sweeps taken (re-view sweeps included)
  int image_reuses = 0;         ///< sweep3d: picks after which the image was re-used (no re-sweep)
  int joint_probes = 0;         ///< sweep3d: cup touches where touching boxes would have a joint
  int joint_probe_leaks = 0;    ///< ... of which leaked (a joint: touching boxes, not grasped)
  int probed_picks = 0;         ///< sweep3d: grasps of boxes verified by the joint probe
  double picks_per_hour = 0.0;  ///< over all pallets: picks / (robot + perception time)
  double cycle_mean_s = 0.0;    ///< mean cycle time per pick
  double perception_per_pick_ms = 0.0;
  double perception_fraction = 0.0;  ///< perception time / total time
};

/// `models_3d`: the box types of the sweep3d pallets (random_pallet; empty = the defaults). The
/// perception must know the same models.
PalletEval evaluate_pallets(PalletMode mode, int count, std::uint64_t seed,
                            const Perception& perception,
                            const std::vector<algo::BoxModel>& models_3d = {});

struct CalibrationEval {
  int trials = 0, refused = 0;
  double rotation_mean_deg = 0.0, translation_mean_mm = 0.0;
  double rotation_max_deg = 0.0, translation_max_mm = 0.0;
  double rms_mean_mm = 0.0;
};

/// The calibration bar: 5 pairs from 5 robot positions, 1 mm sensor noise per axis, 0.1 mm jog
/// noise, `trials` times, against a mount 2 deg off the CAD one.
CalibrationEval evaluate_calibration(int trials, std::uint64_t seed);

struct Table3Row {
  Vec2 position_mm;  ///< box centre on the pallet
  int measurements = 0, missed = 0;
  double position_mean_mm = 0, position_std_mm = 0, orientation_mean_deg = 0,
         orientation_std_deg = 0;
};

struct Table3Eval {
  std::vector<Table3Row> rows;
  double position_mean_mm = 0.0, orientation_mean_deg = 0.0;  ///< over all measurements
  CalibrationEval calibration;  ///< the calibration(s) whose error the grasps include
};

/// Paper 001 Table 3 in simulation: the calibration box (350 x 250 x 150) at 15 positions on the
/// pallet, 20 measurements each (fresh sensor noise); each measurement runs the layer2d flow up to
/// the grasp with T_tool_sensor from a simulated calibration (a new one per measurement), and
/// compares the grasp (position of the tool, yaw) with the box's true top-face centre and axis.
Table3Eval evaluate_table3(const Perception& perception, std::uint64_t seed,
                           int measurements_per_position = 20);

}  // namespace depal::sim
