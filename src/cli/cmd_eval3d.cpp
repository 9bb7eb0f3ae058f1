// depal eval3d: detection quality on simulated 3D scenes (jumbled / neat / tight, LMS sweep and
// depth camera): recall, precision and grasp errors per scene kind, as a table or JSON
// (docs/detect3d.md).

#include <algorithm>
#include <cstdio>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "command.hpp"
#include "depal/interfaces/models_json.hpp"
#include "depal/sim/eval3d.hpp"

namespace depal::cli {

namespace {

struct Options {
  std::uint64_t seed = 1;
  int count = 20;
  bool json = false;
  bool misses = false;
  bool pose_errors = false;
  bool no_refine = false;
  std::string models;  ///< optional MODELS.json replacing the two default models
  std::vector<std::string> scenes;
  std::vector<std::string> sensors;
};

struct Summary {
  double median = 0.0, p95 = 0.0, max = 0.0;
  nlohmann::json json() const { return {{"median", median}, {"p95", p95}, {"max", max}}; }
};

// Median, 95th percentile (nearest rank) and maximum.
Summary summarise(std::vector<double> v) {
  if (v.empty()) return {};
  std::sort(v.begin(), v.end());
  const size_t rank95 = (95 * v.size() + 99) / 100;
  return {v[v.size() / 2], v[rank95 - 1], v.back()};
}

// Issue 3's grasp bars: --pose-errors lists the detections beyond any of them.
constexpr double kPositionBarMm = 5.0, kNormalBarDeg = 1.0, kYawBarDeg = 1.0;

int run_eval3d(const Options& o) {
  if (o.count < 1 || o.count > 1000) throw std::invalid_argument("--count must be in 1..1000");
  sim::Eval3dConfig config;
  config.seed = o.seed;
  config.count = o.count;
  config.refine = !o.no_refine;
  if (!o.models.empty()) config.scenario.scene.models = io::read_models_json(o.models);
  if (!o.scenes.empty()) {
    config.scenes.clear();
    for (const auto& s : o.scenes) config.scenes.push_back(sim::parse_scene_kind(s));
  }
  if (!o.sensors.empty()) {
    config.sensors.clear();
    for (const auto& s : o.sensors) config.sensors.push_back(sim::parse_sensor_kind(s));
  }
  const auto rows = sim::run_eval3d(config);
  nlohmann::json out = nlohmann::json::array();
  if (!o.json)
    std::printf("%-8s %-7s %5s %8s %8s %7s %8s %6s %9s %17s %17s %17s %8s\n", "scene", "sensor",
                "runs", "eligible", "detected", "recall", "reported", "false", "precision",
                "pos_mm med/95/max", "nrm_deg med/95/max", "yaw_deg med/95/max", "ms_med");
  for (const auto& r : rows) {
    std::vector<double> pos, nrm, yaw;
    for (const auto& e : r.total.errors) {
      pos.push_back(e.grasp_position_mm);
      nrm.push_back(e.grasp_normal_deg);
      yaw.push_back(e.yaw_deg);
    }
    const Summary p = summarise(pos), n = summarise(nrm), y = summarise(yaw),
                  t = summarise(r.detect_ms);
    const std::string scene(sim::to_string(r.scene)), sensor(sim::to_string(r.sensor));
    if (!o.json)
      std::printf(
          "%-8s %-7s %5d %8d %8d %7.3f %8d %6d %9.3f %5.2f/%5.2f/%5.2f %5.2f/%5.2f/%5.2f "
          "%5.2f/%5.2f/%5.2f %8.1f\n",
          scene.c_str(), sensor.c_str(), r.scenarios, r.total.eligible, r.total.eligible_detected,
          r.recall(), r.total.reported, r.total.false_boxes, r.precision(), p.median, p.p95, p.max,
          n.median, n.p95, n.max, y.median, y.p95, y.max, t.median);
    if (!o.json && !r.total.misses.empty()) {
      std::printf("  missed:");
      for (const auto& [reason, count] : r.total.misses)
        std::printf(" %s %d", reason.c_str(), count);
      std::printf("\n");
      if (o.misses)
        for (const auto& m : r.total.miss_descriptions) std::printf("    %s\n", m.c_str());
    }
    if (!o.json && o.misses)
      for (const auto& f : r.total.false_descriptions) std::printf("  false: %s\n", f.c_str());
    std::vector<std::string> beyond;
    for (size_t i = 0; i < r.total.errors.size(); ++i) {
      const auto& e = r.total.errors[i];
      if (e.grasp_position_mm > kPositionBarMm || e.grasp_normal_deg > kNormalBarDeg ||
          e.yaw_deg > kYawBarDeg)
        beyond.push_back(r.total.error_descriptions[i]);
    }
    if (!o.json && o.pose_errors)
      for (const auto& b : beyond) std::printf("  pose: %s\n", b.c_str());
    out.push_back({{"scene", scene},
                   {"sensor", sensor},
                   {"scenarios", r.scenarios},
                   {"eligible", r.total.eligible},
                   {"eligible_detected", r.total.eligible_detected},
                   {"recall", r.recall()},
                   {"reported", r.total.reported},
                   {"correct", r.total.correct},
                   {"false_boxes", r.total.false_boxes},
                   {"false_descriptions", r.total.false_descriptions},
                   {"misses", r.total.misses},
                   {"miss_descriptions", r.total.miss_descriptions},
                   {"precision", r.precision()},
                   {"wrong_picks", r.total.graspable_wrong},
                   {"grasp_position_error_mm", p.json()},
                   {"grasp_normal_error_deg", n.json()},
                   {"yaw_error_deg", y.json()},
                   {"beyond_pose_bars", beyond},
                   {"matches", r.total.error_descriptions},
                   {"detect_ms", t.json()}});
  }
  if (o.json)
    std::cout << nlohmann::json{{"seed", o.seed}, {"count", o.count}, {"rows", out}}.dump(2)
              << "\n";
  return kExitOk;
}

const bool registered = register_command(
    "eval3d", "Recall, precision and grasp errors of the 3D detection on simulated scenes",
    [](CLI::App& app) {
      auto o = std::make_shared<Options>();
      app.add_option("--seed", o->seed, "Seed of the first scene (scene i uses seed + i)");
      app.add_option("--count", o->count, "Scenes per (scene kind, sensor)");
      app.add_flag("--json", o->json, "Print JSON instead of the table");
      app.add_flag("--misses", o->misses,
                   "Table: also list every missed eligible box and every false box");
      app.add_flag("--pose-errors", o->pose_errors,
                   "Table: also list every detection beyond the grasp bars (5 mm, 1 deg, 1 deg)");
      app.add_flag("--no-refine", o->no_refine,
                   "Detect without the final grasp pose refinement (for comparison)");
      app.add_option("--models", o->models,
                     "MODELS.json with the box types of the scenes (default: carton and tray)");
      app.add_option("--scene", o->scenes, "Scene kinds (default: jumbled neat tight)")
          ->check(CLI::IsMember({"jumbled", "neat", "tight"}));
      app.add_option("--sensor", o->sensors, "Sensors (default: sweep camera)")
          ->check(CLI::IsMember({"sweep", "camera"}));
      return [o] { return run_eval3d(*o); };
    });

}  // namespace

}  // namespace depal::cli
