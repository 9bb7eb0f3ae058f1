#include "depal/cell/flow_log.hpp"

namespace depal::cell {

const char* to_string(StepKind kind) {
  switch (kind) {
    case StepKind::kMove:
      return "move";
    case StepKind::kScan:
      return "scan";
    case StepKind::kDetect:
      return "detect";
    case StepKind::kTest:
      return "test";
    case StepKind::kChoice:
      return "choice";
    case StepKind::kRefuse:
      return "refuse";
    case StepKind::kDescend:
      return "descend";
    case StepKind::kReview:
      return "review";
    case StepKind::kIntervention:
      return "intervention";
    case StepKind::kEmpty:
      return "empty";
    case StepKind::kResult:
      return "result";
  }
  return "?";
}

}  // namespace depal::cell
