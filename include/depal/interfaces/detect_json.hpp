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

/// Adds the mOSD label score to an overlay (`depal detect --mosd-labels --png`): the boundaries
/// between different label classes (sim::mosd_class; object / object and object / table, not
/// table / no point) in magenta, and a circle of radius_px around each vertex: cyan when it is
/// within radius_px of such a boundary (sim::near_label_boundary), orange when only of an
/// object's edge against a camera shadow (sim::near_shadowed_label_boundary), red when neither.
void draw_label_score(Image& img, const OrganizedCloud& labelled,
                      std::span<const algo::SceneVertex> vertices, double radius_px);

}  // namespace depal::io
