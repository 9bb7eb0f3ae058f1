#pragma once
// Per-box ground truth of a simulated 3D scene: pose, size, model, what lies on it, how much of
// each face the sensor saw, and the grasp face.

#include <array>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "depal/sim/scene.hpp"

namespace depal::sim {

/// Where the sensor observes a world point from: its origin (world), or nullopt when the point is
/// outside the sensor's coverage (SweepSensor::viewpoint, CameraSensor::viewpoint).
using ViewpointFn = std::function<std::optional<Vec3>(const Vec3& p_world)>;

struct TruthConfig {
  int face_grid = 10;  ///< each face is sampled at the centres of a face_grid x face_grid grid
  /// A sample is seen when the first surface along the sensor's ray to it is this box, within
  /// this distance (mm) of the sample.
  double line_of_sight_tolerance_mm = 1.0;
  double on_top_tolerance_mm = 2.0;  ///< Scene::boxes_on_top_of tolerance
  /// Throws std::invalid_argument naming the first bad field.
  void validate() const;
};

/// Faces in OrientedBox / RayHit order: 0..5 = -x, +x, -y, +y, -z, +z of the box frame.
inline constexpr std::array<const char*, 6> kFaceNames{"-x", "+x", "-y", "+y", "-z", "+z"};

struct BoxTruth {
  int index = -1;  ///< index in Scene::boxes
  std::string model;
  OrientedBox box;          ///< pose (centre, axes) and full size, world frame, mm
  std::vector<int> on_top;  ///< indices of the boxes resting on this one (empty: free to lift)
  /// Fraction in [0, 1] of each face's samples that the sensor saw (faces as kFaceNames):
  /// facing the sensor, inside its coverage and with a clear line of sight.
  std::array<double, 6> visible_fraction{};
  int grasp_face = 5;  ///< the face whose outward normal is nearest world up (+z)
  Vec3 grasp_position_world = Vec3::Zero();  ///< centre of the grasp face
  Vec3 grasp_normal_world = Vec3::UnitZ();   ///< outward unit normal of the grasp face

  bool free() const { return on_top.empty(); }
  double grasp_visible_fraction() const {
    return visible_fraction[static_cast<size_t>(grasp_face)];
  }
};

/// Ground truth of every present box of the scene, in Scene::boxes order.
std::vector<BoxTruth> compute_truth(const Scene& scene, const ViewpointFn& viewpoint,
                                    const TruthConfig& config = {});

/// Visible fraction of one face (0..5) of box `index` (see BoxTruth::visible_fraction).
double face_visible_fraction(const Scene& scene, int index, int face, const ViewpointFn& viewpoint,
                             const TruthConfig& config = {});

}  // namespace depal::sim
