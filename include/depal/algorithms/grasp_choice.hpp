#pragma once
// Which verified box to pick (paper 000, section 2.4.2 and the issue): the box whose grasp face
// (the exposed face whose outward normal is nearest up) is highest, with nothing detected on top
// of it - neither occluder pixels over the face nor another verified box above its footprint.
// Exactly one box (or none) gets graspable = true; every other box gets a reason.

#include <span>

#include "depal/algorithms/box_recognition.hpp"

namespace depal::algo {

struct GraspChoiceConfig {
  double above_margin_mm = 5.0;  ///< another box counts as "on top" when its lowest point is this
                                 ///< far above the grasp face or more, over the face's footprint
};

/// Sets free / graspable / reason on every box (z up frame). Returns the chosen index or -1.
int choose_grasp(std::span<DetectedBox> boxes, const GraspChoiceConfig& config);

}  // namespace depal::algo
