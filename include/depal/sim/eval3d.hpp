#pragma once
// Scoring 3D detections against simulated ground truth (`depal eval3d`): per scene kind and
// sensor, recall over the free boxes whose grasp face is mostly visible, precision over every
// reported box, and the grasp errors of the correct detections.

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "depal/algorithms/detect3d.hpp"
#include "depal/sim/scenario3d.hpp"

namespace depal::sim {

struct MatchConfig {
  double max_centre_error_mm = 20.0;    ///< a detection is correct within this of a true box ...
  double max_rotation_error_deg = 4.0;  ///< ... and this rotation error (box symmetries allowed)
  double min_grasp_visible = 0.7;       ///< recall counts free boxes with this much grasp face seen
  // Where a missed box was lost (diagnostics only).
  double corner_distance_mm = 30.0;  ///< a scene vertex this near a grasp-face corner is its vertex
  double side_distance_mm = 20.0;  ///< a line this near a grasp-face side (both ends) runs along it
  double side_angle_deg = 10.0;    ///< ... and this parallel to it
  double hypothesis_centre_mm = 40.0;     ///< a tested hypothesis this near the true box ...
  double hypothesis_rotation_deg = 10.0;  ///< ... and this well aligned was a hypothesis of it
};

/// Errors of one detection against one true box (world frame).
struct DetectionError {
  double centre_mm = 0.0;
  double rotation_deg = 0.0;       ///< smallest over the box's symmetries
  double grasp_position_mm = 0.0;  ///< grasp face centres
  double grasp_normal_deg = 0.0;
  double yaw_deg = 0.0;  ///< in-plane rotation of the grasp face (mod its symmetry)
};

DetectionError detection_error(const algo::DetectedBox& detected, const BoxTruth& truth);

/// Smallest rotation (degrees) between two orientations of a box of size `size_mm` (mm, box
/// axes), over the rotations that map that box onto itself (more than the half turns when two or
/// three of its sides are equal, 0.5 mm).
double box_rotation_error_deg(const Mat3& R_a, const Mat3& R_b, const Vec3& size_mm);

/// Why an eligible true box was not detected (detection frame of `result`):
///   "rejected_<reason>"  hypotheses near the box (from a vertex or a face region) were refused;
///                        the reason of the one that got furthest (algo::to_string(Rejection));
///   "verified_off_pose"  a hypothesis near it was verified, but its pose is outside the match;
/// and when no hypothesis near it reached the image tests, stage by stage:
///   "no_edge_lines"      no two adjacent sides of its grasp face have an edge line along them;
///   "no_vertex"          such lines exist, but no scene vertex lies at a grasp-face corner;
///   "no_hypothesis"      a vertex exists (the vertex went to another box, no LFS matched, the
///                        test budget).
/// `detail` gets a one-line description of the evidence.
std::string miss_reason(const BoxTruth& truth, const algo::Detect3dResult& result,
                        const algo::ModelDatabase& db, const MatchConfig& config,
                        std::string* detail = nullptr);

struct ScenarioScore {
  int truth_boxes = 0;
  int eligible = 0;  ///< free, grasp face visible >= min_grasp_visible
  int eligible_detected = 0;
  int reported = 0;                    ///< boxes the detector reported
  int correct = 0;                     ///< reported boxes matching a true box
  int false_boxes = 0;                 ///< reported boxes matching none (precision failures)
  int graspable_wrong = 0;             ///< the chosen box is not a free true box
  std::vector<DetectionError> errors;  ///< of the correct detections
  /// One line per correct detection (same order as errors): the true box (model, centre, tilt,
  /// grasp face seen), where the detection came from (vertex / face region, box / surface) and
  /// its evidence; for finding where the worst pose errors come from.
  std::vector<std::string> error_descriptions;
  std::vector<std::string> false_descriptions;  ///< what the false boxes were
  std::map<std::string, int> misses;            ///< eligible boxes not detected, by miss_reason
  std::vector<std::string> miss_descriptions;   ///< one line per missed eligible box
};

/// Matches detections (world frame) to the scenario's truth.
ScenarioScore score_detections(const Scenario3d& scenario, const algo::Detect3dResult& result,
                               const algo::ModelDatabase& db, const MatchConfig& config = {});

/// The detection settings for a simulated sensor (rays and noise of that sensor).
algo::Detect3dConfig detection_config_for(const Scenario3d& scenario);

struct Eval3dConfig {
  std::uint64_t seed = 1;
  int count = 20;  ///< scenarios per (scene kind, sensor)
  std::vector<SceneKind> scenes{SceneKind::jumbled, SceneKind::neat, SceneKind::tight};
  std::vector<SensorKind> sensors{SensorKind::sweep, SensorKind::camera};
  Scenario3dConfig scenario;
  MatchConfig match;
  bool refine = true;  ///< the detector's final pose refinement (Detect3dConfig::refine)
};

struct Eval3dRow {
  SceneKind scene = SceneKind::jumbled;
  SensorKind sensor = SensorKind::sweep;
  int scenarios = 0;
  ScenarioScore total;  ///< summed over the scenarios (errors concatenated)
  std::vector<double> detect_ms;
  double recall() const {
    return total.eligible ? double(total.eligible_detected) / total.eligible : 1.0;
  }
  double precision() const { return total.reported ? double(total.correct) / total.reported : 1.0; }
};

std::vector<Eval3dRow> run_eval3d(const Eval3dConfig& config);

}  // namespace depal::sim
