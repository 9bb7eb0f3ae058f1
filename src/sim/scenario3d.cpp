#include "depal/sim/scenario3d.hpp"

#include <stdexcept>
#include <string>

namespace depal::sim {

namespace {

/// SplitMix64 finaliser: decorrelates the sensor noise seed from the scene seed.
std::uint64_t mix(std::uint64_t x) {
  x += 0x9e3779b97f4a7c15ull;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ull;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebull;
  return x ^ (x >> 31);
}

}  // namespace

std::string_view to_string(SensorKind kind) {
  return kind == SensorKind::sweep ? "sweep" : "camera";
}

SensorKind parse_sensor_kind(std::string_view name) {
  if (name == "sweep") return SensorKind::sweep;
  if (name == "camera") return SensorKind::camera;
  throw std::invalid_argument("unknown sensor kind '" + std::string(name) + "' (sweep or camera)");
}

Scenario3d simulate_scenario(SceneKind scene_kind, SensorKind sensor_kind, std::uint64_t seed,
                             const Scenario3dConfig& config) {
  Scenario3d out;
  out.scene_kind = scene_kind;
  out.sensor_kind = sensor_kind;
  out.seed = seed;
  out.models = config.scene.models;
  out.scene = generate_scene(scene_kind, config.scene, seed);
  if (sensor_kind == SensorKind::sweep) {
    SweepConfig c = config.sweep;
    c.lms.seed = mix(seed ^ mix(c.lms.seed));
    const SweepSensor sensor(c);
    SweepScan scan = sensor.scan(out.scene);
    out.cloud = std::move(scan.cloud);
    out.T_world_sensor = std::move(scan.T_world_sensor);
    out.truth = compute_truth(
        out.scene, [&](const Vec3& p) { return sensor.viewpoint(p); }, config.truth);
  } else {
    CameraConfig c = config.camera;
    c.seed = mix(seed ^ mix(c.seed));
    const CameraSensor sensor(c);
    CameraFrame frame = sensor.capture(out.scene);
    out.cloud = std::move(frame.cloud);
    out.T_world_sensor = {frame.T_world_camera};
    out.intrinsics = c.intrinsics;
    out.truth = compute_truth(
        out.scene, [&](const Vec3& p) { return sensor.viewpoint(p); }, config.truth);
  }
  return out;
}

}  // namespace depal::sim
