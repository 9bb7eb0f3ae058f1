#pragma once
// The result file of `depal detect` (docs/detect3d.md) and its overlay image: boxes in the
// cloud's frame (mm, quaternion w x y z), the grasp face, why a box is (not) graspable, the
// refused hypotheses by reason, and every stage's counts and times.

#include <nlohmann/json.hpp>
#include <span>

#include "depal/algorithms/detect3d.hpp"
#include "depal/interfaces/image.hpp"

namespace depal::io {

/// The result JSON of one cloud (without "timing_ms", which the caller adds for --repeat).
nlohmann::json detection_json(const algo::Detect3dResult& result, const algo::ModelDatabase& db);

/// Range image (height in the detection frame) with edge pixels (red: jump, green: crease),
/// lines (blue), vertices (yellow) and the grasp faces of verified boxes (green: the pick,
/// orange: others).
Image detection_overlay(const algo::Detect3dResult& result);

}  // namespace depal::io
