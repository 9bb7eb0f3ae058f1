#include "depal/sim/truth3d.hpp"

#include <cmath>
#include <stdexcept>
#include <utility>

namespace depal::sim {

namespace {

/// Outward unit normal of face f in the box frame.
Vec3 face_normal_box(int f) {
  Vec3 n = Vec3::Zero();
  n[f / 2] = (f % 2) ? 1.0 : -1.0;
  return n;
}

}  // namespace

void TruthConfig::validate() const {
  if (face_grid < 1 || face_grid > 200)
    throw std::invalid_argument("TruthConfig: face_grid in 1..200");
  if (!(line_of_sight_tolerance_mm > 0.0))
    throw std::invalid_argument("TruthConfig: line_of_sight_tolerance_mm must be > 0");
  if (!(on_top_tolerance_mm >= 0.0))
    throw std::invalid_argument("TruthConfig: on_top_tolerance_mm must be >= 0");
}

double face_visible_fraction(const Scene& scene, int index, int face, const ViewpointFn& viewpoint,
                             const TruthConfig& config) {
  config.validate();
  const OrientedBox& box = scene.boxes[static_cast<size_t>(index)].box;
  const int axis = face / 2, a1 = (axis + 1) % 3, a2 = (axis + 2) % 3;
  const Vec3 h = box.half();
  const Vec3 n_world = box.T_world_box.linear() * face_normal_box(face);
  const int g = config.face_grid;
  int seen = 0;
  for (int i = 0; i < g; ++i) {
    for (int j = 0; j < g; ++j) {
      Vec3 p_box = Vec3::Zero();
      p_box[axis] = (face % 2) ? h[axis] : -h[axis];
      p_box[a1] = h[a1] * (2.0 * (i + 0.5) / g - 1.0);
      p_box[a2] = h[a2] * (2.0 * (j + 0.5) / g - 1.0);
      const Vec3 p = box.T_world_box * p_box;
      const auto s = viewpoint(p);
      if (!s) continue;
      const Vec3 to_sample = p - *s;
      const double dist = to_sample.norm();
      if (dist < 1e-9 || n_world.dot(to_sample) >= 0.0) continue;  // face turned away
      const auto hit =
          raycast(scene, *s, to_sample / dist, dist + 10.0 * config.line_of_sight_tolerance_mm);
      if (hit && hit->what == index &&
          std::abs(hit->distance_mm - dist) <= config.line_of_sight_tolerance_mm)
        ++seen;
    }
  }
  return static_cast<double>(seen) / (g * g);
}

std::vector<BoxTruth> compute_truth(const Scene& scene, const ViewpointFn& viewpoint,
                                    const TruthConfig& config) {
  config.validate();
  std::vector<BoxTruth> out;
  for (size_t i = 0; i < scene.boxes.size(); ++i) {
    if (!scene.boxes[i].present) continue;
    BoxTruth t;
    t.index = static_cast<int>(i);
    t.model = scene.boxes[i].model;
    t.box = scene.boxes[i].box;
    t.on_top = scene.boxes_on_top_of(t.index, config.on_top_tolerance_mm);
    double best_up = -2.0;
    for (int f = 0; f < 6; ++f) {
      t.visible_fraction[static_cast<size_t>(f)] =
          face_visible_fraction(scene, t.index, f, viewpoint, config);
      const Vec3 n = t.box.T_world_box.linear() * face_normal_box(f);
      if (n.z() > best_up) {
        best_up = n.z();
        t.grasp_face = f;
        t.grasp_normal_world = n;
      }
    }
    t.grasp_position_world =
        t.box.T_world_box * face_normal_box(t.grasp_face).cwiseProduct(t.box.half());
    out.push_back(std::move(t));
  }
  return out;
}

}  // namespace depal::sim
