// depal simulate3d: simulated 3D acquisitions (LMS sweep or depth camera) of jumbled, neat or
// tightly packed pallets -> organized PCDs, models.json and truth.json (docs/sim3d.md).

#include <cstdio>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "command.hpp"
#include "depal/interfaces/models_json.hpp"
#include "depal/interfaces/pcd.hpp"
#include "depal/interfaces/text.hpp"
#include "depal/interfaces/truth_json.hpp"

namespace depal::cli {

namespace {

struct Options {
  std::string out_dir;
  std::string scene;
  std::string sensor;
  std::string models;  ///< optional MODELS.json replacing the two default models
  long long seed = 1;  ///< >= 0 (checked by the option)
  int count = 1;
};

std::string cloud_file_name(const sim::Scenario3d& s) {
  char buf[96];
  std::snprintf(
      buf, sizeof buf, "%s_%s_%04llu.pcd", std::string(sim::to_string(s.scene_kind)).c_str(),
      std::string(sim::to_string(s.sensor_kind)).c_str(), static_cast<unsigned long long>(s.seed));
  return buf;
}

/// PCD VIEWPOINT (metres, w x y z): the camera pose, or the sweep's middle scan line.
std::array<double, 7> viewpoint_of(const sim::Scenario3d& s) {
  const Iso3& T = s.T_world_sensor[s.T_world_sensor.size() / 2];
  Quat q(T.linear());
  q.normalize();
  const Vec3 t = T.translation() / 1000.0;
  return {t.x(), t.y(), t.z(), q.w(), q.x(), q.y(), q.z()};
}

int run_simulate3d(const Options& o) {
  const sim::SceneKind scene = sim::parse_scene_kind(o.scene);
  const sim::SensorKind sensor = sim::parse_sensor_kind(o.sensor);
  if (o.count < 1 || o.count > 10000) throw std::invalid_argument("--count must be in 1..10000");
  sim::Scenario3dConfig config;
  if (!o.models.empty()) config.scene.models = io::read_models_json(o.models);
  config.scene.validate();
  std::vector<nlohmann::json> entries;
  for (int i = 0; i < o.count; ++i) {
    const sim::Scenario3d s = sim::simulate_scenario(
        scene, sensor, static_cast<std::uint64_t>(o.seed) + static_cast<std::uint64_t>(i), config);
    const std::string file = cloud_file_name(s);
    io::PcdCloud pcd = io::to_pcd(s.cloud);
    pcd.header.viewpoint = viewpoint_of(s);
    io::write_pcd_raw(o.out_dir + "/" + file, pcd, io::PcdEncoding::binary);
    entries.push_back(io::scenario_truth_json(s, file));
  }
  io::write_models_json(o.out_dir + "/models.json", config.scene.models);
  io::write_file_atomic(o.out_dir + "/truth.json", io::format_truth_json(entries));
  std::cerr << "depal simulate3d: " << o.count << " " << o.scene << " " << o.sensor
            << " cloud(s) -> " << o.out_dir << "\n";
  return kExitOk;
}

const bool registered = register_command(
    "simulate3d", "Simulate 3D clouds (LMS sweep or depth camera) of box piles with ground truth",
    [](CLI::App& app) {
      auto o = std::make_shared<Options>();
      app.add_option("--out-dir", o->out_dir,
                     "Output folder for the PCDs, models.json and truth.json")
          ->required();
      app.add_option("--scene", o->scene, "Scene kind")
          ->required()
          ->check(CLI::IsMember({"jumbled", "neat", "tight"}));
      app.add_option("--sensor", o->sensor, "Sensor")
          ->required()
          ->check(CLI::IsMember({"sweep", "camera"}));
      app.add_option("--seed", o->seed, "Seed of the first scene (scene i uses seed + i)")
          ->check(CLI::NonNegativeNumber);
      app.add_option("--count", o->count, "Number of scenes")->check(CLI::Range(1, 10000));
      app.add_option("--models", o->models,
                     "MODELS.json with the box types (default: carton and tray)");
      return [o] { return run_simulate3d(*o); };
    });

}  // namespace

}  // namespace depal::cli
