#pragma once
// What an operation flow did, step by step (the issue: "report every step: pose, scan,
// detections, choice, reason"), for JSON output and the HTML report.

#include <string>
#include <vector>

#include "depal/geometry/types.hpp"

namespace depal::cell {

enum class StepKind {
  kMove,          ///< robot motion (scan pose, re-view, test touch, ...)
  kScan,          ///< one 2D scan line or one 3D sweep
  kDetect,        ///< perception result
  kTest,          ///< vacuum orientation test (case A/B)
  kChoice,        ///< the detection chosen and the grasp sent
  kRefuse,        ///< a detection or move refused for safety, with the reason
  kDescend,       ///< layer empty: next layer
  kReview,        ///< predefined re-view move
  kIntervention,  ///< human intervention requested
  kEmpty,         ///< pallet empty
  kResult,        ///< the robot's report on a grasp
};

const char* to_string(StepKind kind);

struct FlowStep {
  StepKind kind = StepKind::kMove;
  double clock_s = 0.0;                 ///< robot clock when the step ended
  Iso3 T_base_tool = Iso3::Identity();  ///< tool pose at the step
  int detections = 0;                   ///< detections (kDetect) / points in the scan area (kScan)
  double perception_s = 0.0;            ///< measured perception wall time of this step
  std::string detail;                   ///< what and why, one line
  std::vector<Vec3> points_pallet;      ///< detected corners / vertices (pallet frame) for views
};

class FlowLog {
 public:
  void add(FlowStep step) { steps_.push_back(std::move(step)); }
  const std::vector<FlowStep>& steps() const { return steps_; }

 private:
  std::vector<FlowStep> steps_;
};

}  // namespace depal::cell
