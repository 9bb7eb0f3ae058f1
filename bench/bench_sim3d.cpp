// Simulation speed of the 3D sensors: a 151 x 401 LMS sweep and a 640 x 480 camera frame over a
// jumbled pile (12 boxes) and over three neat layers of the small model (about 36 boxes).

#include <benchmark/benchmark.h>

#include "depal/sim/scenario3d.hpp"

namespace {

using namespace depal::sim;

Scene dozens_of_boxes() {
  SceneGenConfig c;
  c.models = {c.models[1]};
  c.layers = 3;
  c.top_layer_removed_max = 0.0;
  return generate_scene(SceneKind::neat, c, 1);
}

void BM_Sweep(benchmark::State& state, bool many) {
  const Scene s =
      many ? dozens_of_boxes() : generate_scene(SceneKind::jumbled, SceneGenConfig{}, 1);
  const SweepSensor sensor(SweepConfig{});
  for (auto _ : state) benchmark::DoNotOptimize(sensor.scan(s));
  state.counters["boxes"] = static_cast<double>(s.boxes.size());
}

void BM_Camera(benchmark::State& state, bool many) {
  const Scene s =
      many ? dozens_of_boxes() : generate_scene(SceneKind::jumbled, SceneGenConfig{}, 1);
  const CameraSensor sensor(CameraConfig{});
  for (auto _ : state) benchmark::DoNotOptimize(sensor.capture(s));
  state.counters["boxes"] = static_cast<double>(s.boxes.size());
}

void BM_Scenario(benchmark::State& state, SensorKind sensor) {
  std::uint64_t seed = 1;
  for (auto _ : state)
    benchmark::DoNotOptimize(simulate_scenario(SceneKind::jumbled, sensor, seed++));
}

BENCHMARK_CAPTURE(BM_Sweep, jumbled, false)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Sweep, dozens, true)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Camera, jumbled, false)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Camera, dozens, true)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Scenario, sweep, SensorKind::sweep)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Scenario, camera, SensorKind::camera)->Unit(benchmark::kMillisecond);

}  // namespace
