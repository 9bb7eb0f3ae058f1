// The pixel stages of the 3D detection alone (range filter, range edges, face regions, edge
// lines) on the 640 x 480 camera cloud and the 151 x 401 sweep of bench_detect's jumbled scene,
// on one thread (arg 0) or two (arg 1). Each stage reads the previous stages' output, computed
// once. The CPU column is the process CPU time (both threads): on a shared machine a steadier
// measure of a stage's work than the wall time (Time column), which also counts waiting for a
// core.

#include <benchmark/benchmark.h>

#include "depal/algorithms/detect3d.hpp"
#include "depal/algorithms/edge_lines.hpp"
#include "depal/algorithms/face_regions.hpp"
#include "depal/algorithms/range_edges.hpp"
#include "depal/algorithms/range_filter.hpp"
#include "depal/sim/eval3d.hpp"

namespace {

using namespace depal;

// The scene, its detection settings and its features (the simulated clouds are z up: the
// detection frame is the cloud frame).
struct Stages {
  sim::Scenario3d scenario;
  algo::Detect3dConfig config;
  algo::Detect3dResult features;
  algo::RangeEdgeConfig edges;

  Stages(sim::SensorKind sensor, bool parallel)
      : scenario(sim::simulate_scenario(sim::SceneKind::jumbled, sensor, 3)),
        config(sim::detection_config_for(scenario)),
        features(algo::detect_features(scenario.cloud, config)),
        edges(config.edges) {
    edges.rays = config.rays_cloud.kind == algo::SensorRays::Kind::kParallel
                     ? algo::SensorRays::parallel(-Vec3::UnitZ())
                     : config.rays_cloud;
    edges.parallel = parallel;
    config.filter.parallel = parallel;
    config.regions.parallel = parallel;
  }
};

sim::SensorKind sensor_of(int camera) {
  return camera ? sim::SensorKind::camera : sim::SensorKind::sweep;
}

// Args: (camera, parallel).
void BM_PixelStage_Filter(benchmark::State& state) {
  const Stages s(sensor_of(static_cast<int>(state.range(0))), state.range(1) != 0);
  for (auto _ : state) {
    auto r = algo::filter_range_image(s.scenario.cloud, s.config.filter);
    benchmark::DoNotOptimize(r.cloud.points_mm.data());
  }
}

void BM_PixelStage_Edges(benchmark::State& state) {
  const Stages s(sensor_of(static_cast<int>(state.range(0))), state.range(1) != 0);
  for (auto _ : state) {
    auto r = algo::detect_range_edges(s.features.cloud_detect, s.edges);
    benchmark::DoNotOptimize(r.map.flags.data());
  }
}

void BM_PixelStage_Regions(benchmark::State& state) {
  const Stages s(sensor_of(static_cast<int>(state.range(0))), state.range(1) != 0);
  for (auto _ : state) {
    auto r = algo::find_face_regions(s.features.cloud_detect, s.features.edges, s.config.regions);
    benchmark::DoNotOptimize(r.regions.data());
  }
}

void BM_PixelStage_Lines(benchmark::State& state) {
  const Stages s(sensor_of(static_cast<int>(state.range(0))), state.range(1) != 0);
  algo::EdgeLineConfig lc = s.config.lines;
  lc.noise_mm = s.edges.scan.resolution_mm + s.edges.scan.random_error_mm;
  lc.noise_per_m2 = s.edges.noise.resolution_per_m2 + s.edges.noise.random_error_per_m2;
  lc.rays = s.edges.rays;
  for (auto _ : state) {
    auto r = algo::extract_edge_lines(s.features.cloud_detect, s.features.edges, lc);
    benchmark::DoNotOptimize(r.lines.data());
  }
}

void stage_args(benchmark::internal::Benchmark* b) {
  b->Args({1, 0})->Args({1, 1})->Args({0, 0})->Unit(benchmark::kMillisecond);
  b->MeasureProcessCPUTime()->UseRealTime();
}

BENCHMARK(BM_PixelStage_Filter)->Apply(stage_args);
BENCHMARK(BM_PixelStage_Edges)->Apply(stage_args);
BENCHMARK(BM_PixelStage_Regions)->Apply(stage_args);
BENCHMARK(BM_PixelStage_Lines)->Args({1, 0})->Args({0, 0})->Unit(benchmark::kMillisecond);

}  // namespace
