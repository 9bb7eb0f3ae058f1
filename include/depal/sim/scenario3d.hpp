#pragma once
// One simulated 3D acquisition in a call: scene + cloud + ground truth from (scene kind, sensor
// kind, seed). The evaluator (eval3d) and `depal simulate3d` both use this.

#include <cstdint>
#include <optional>
#include <string_view>
#include <vector>

#include "depal/sim/camera3d.hpp"
#include "depal/sim/scenes3d.hpp"
#include "depal/sim/sweep.hpp"
#include "depal/sim/truth3d.hpp"

namespace depal::sim {

enum class SensorKind { sweep, camera };

std::string_view to_string(SensorKind kind);
/// "sweep" or "camera"; anything else throws std::invalid_argument.
SensorKind parse_sensor_kind(std::string_view name);

struct Scenario3dConfig {
  SceneGenConfig scene;
  SweepConfig sweep;    ///< used for SensorKind::sweep
  CameraConfig camera;  ///< used for SensorKind::camera
  TruthConfig truth;
};

struct Scenario3d {
  SceneKind scene_kind = SceneKind::jumbled;
  SensorKind sensor_kind = SensorKind::sweep;
  std::uint64_t seed = 0;
  std::vector<algo::BoxModel> models;  ///< the box types the scene was drawn from
  Scene scene;
  /// Sweep: row = scan line, column = beam; camera: the pixel grid. World frame (z up), mm.
  OrganizedCloud cloud;
  /// Sweep: the sensor pose of every row; camera: one entry, T_world_camera.
  std::vector<Iso3> T_world_sensor;
  std::optional<CameraIntrinsics> intrinsics;  ///< camera only
  std::vector<BoxTruth> truth;                 ///< every box of the scene
};

/// Scene from `seed`, sensor noise from a seed derived from `seed` and the sensor config's own
/// seed (so scene and noise are independent but both reproducible).
Scenario3d simulate_scenario(SceneKind scene_kind, SensorKind sensor_kind, std::uint64_t seed,
                             const Scenario3dConfig& config = {});

}  // namespace depal::sim
