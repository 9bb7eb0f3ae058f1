#include "depal/algorithms/grasp_choice.hpp"

#include <algorithm>
#include <string>

namespace depal::algo {

namespace {

// True when box `top` lies above the grasp face of `base`: some corner of `top` is higher than
// the face and falls inside the face's footprint (projected along z).
bool lies_above(const DetectedBox& top, const DetectedBox& base, double margin) {
  const FaceFrame ff = face_frame(base.box, base.grasp_face);
  for (const Vec3& c : top.box.corners_world()) {
    if (c.z() < base.grasp_position.z() + margin) continue;
    const Vec3 d = c - ff.centre;
    const Vec3 flat(d.x(), d.y(), 0.0);
    if (std::abs(flat.dot(ff.u)) <= ff.half.x() && std::abs(flat.dot(ff.v)) <= ff.half.y())
      return true;
  }
  return false;
}

}  // namespace

int choose_grasp(std::span<DetectedBox> boxes, const GraspChoiceConfig& config) {
  int best = -1;
  for (size_t i = 0; i < boxes.size(); ++i) {
    DetectedBox& b = boxes[i];
    b.graspable = false;
    if (!b.free) {
      b.reason =
          "something lies on the grasp face (" + std::to_string(b.on_top) + " points above it)";
      continue;
    }
    for (size_t j = 0; j < boxes.size(); ++j) {
      if (j != i && lies_above(boxes[j], b, config.above_margin_mm)) {
        b.free = false;
        b.reason = "verified box " + std::to_string(j) + " lies above its grasp face";
        break;
      }
    }
    if (!b.free) continue;
    if (best < 0 || b.grasp_position.z() > boxes[static_cast<size_t>(best)].grasp_position.z())
      best = static_cast<int>(i);
  }
  for (size_t i = 0; i < boxes.size(); ++i) {
    DetectedBox& b = boxes[i];
    if (static_cast<int>(i) == best) {
      b.graspable = true;
      b.reason = "highest free grasp face";
    } else if (b.free) {
      b.reason = "free, but box " + std::to_string(best) + " has a higher grasp face";
    }
  }
  return best;
}

}  // namespace depal::algo
