#pragma once
// Runs a PickService to the end on the simulated cell, playing the robot controller's part (the
// paper's KRL program): ask for a grasp, approach, grip, lift, place, report. It also scores
// every pick against the simulator's ground truth.

#include <optional>
#include <string>
#include <vector>

#include "depal/cell/cell_config.hpp"
#include "depal/cell/flow_log.hpp"
#include "depal/cell/pick_service.hpp"
#include "depal/sim/sim_cell.hpp"

namespace depal::sim {

struct PickRecord {
  std::optional<int> box;                  ///< scene index lifted (none when the grasp failed)
  Iso3 T_pallet_grasp = Iso3::Identity();  ///< tool pose at the grasp, pallet frame
  bool ok = false;
  std::string reason;  ///< why it failed (empty when ok)
  double vacuum_kpa = 0.0;
  double cycle_s = 0.0;       ///< robot time since the previous pick + perception time
  double perception_s = 0.0;  ///< measured perception time within the cycle
  /// Distance (mm) from the grasp point to the top-face centre of the box under it and the yaw
  /// error (deg) of the tool x axis against the box's long side; NaN when no box was under it.
  double grasp_offset_mm = 0.0;
  double grasp_yaw_error_deg = 0.0;
  std::vector<bool> present_before;  ///< scene state before the pick (for the report)
};

struct UnloadConfig {
  int max_interventions = 1;  ///< in simulation nobody fixes anything: stop after this many
  int max_picks = 1000;       ///< safety net against a flow that never ends
};

struct UnloadResult {
  std::vector<PickRecord> picks;
  int picked = 0, failed = 0, interventions = 0;
  std::vector<std::string> intervention_reasons;
  bool pallet_empty = false;  ///< the flow declared the pallet empty
  double robot_s = 0.0;       ///< simulated robot time
  double perception_s = 0.0;  ///< measured perception time
  double time_s = 0.0;        ///< robot_s + perception_s
  double picks_per_hour = 0.0;
  std::vector<int> left;  ///< boxes still on the pallet
};

/// Box top-face centre (pallet frame): the centre of the box face whose normal points most up.
Vec3 top_face_centre(const OrientedBox& box);

UnloadResult unload(cell::PickService& flow, const cell::FlowLog& log, const cell::CellConfig& cell,
                    SimRobot& robot, SimGripper& gripper, Scene& scene,
                    const UnloadConfig& config = {});

}  // namespace depal::sim
