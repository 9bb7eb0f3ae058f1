#pragma once
// Where to test a face with the vacuum cup before grasping it when the detector cannot tell one
// box from touching boxes (algo::DetectedBox::may_be_touching_boxes): the joints such boxes would
// have. A cup laid across a joint between two boxes leaks (the joint is open to the air at the
// boxes' sides; the orientation test of paper 001 rests on the same), so a seal on every joint
// line rules those boxes out. Face coordinates: u along the face's first side (length A), v along
// the second (B), mm from the face centre.

#include <span>
#include <vector>

#include "depal/geometry/types.hpp"

namespace depal::cell {

/// Probe points on a face of size (A, B): for every way of making it from touching boxes of the
/// given model sizes as the detector considers it (an n x k grid, n * k >= 2, of one model face
/// whose n sides along u match A and k sides along v match B within tolerance_mm, gaps included),
/// the joint lines at the n-1 (k-1) equal divisions. Every such line passes through some
/// returned point: a line across u paired with one across v, or where it crosses the face's
/// centre line (a centred cup fits on any face the detector verifies for it). Empty when no
/// model grid fits.
std::vector<Vec2> joint_probe_points(const Vec2& face_mm, std::span<const Vec3> model_sizes_mm,
                                     double tolerance_mm);

}  // namespace depal::cell
