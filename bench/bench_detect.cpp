// 3D detection speed (paper 000 pipeline) on a 151 x 401 LMS sweep of a jumbled pile and a
// 640 x 480 depth-camera cloud of the same kind of scene, with the per-stage times as counters
// (wall milliseconds, mean over the iterations; the edge stage scans rows and columns on two
// threads, so edges_rows_ms and edges_cols_ms overlap, and recognition measures image tests ahead
// on a second thread). The CPU column is the process CPU time (both threads), the Time column the
// wall time (UseRealTime: what a robot waits for; iterations are also chosen by it).

#include <benchmark/benchmark.h>

#include "depal/algorithms/detect3d.hpp"
#include "depal/algorithms/face_regions.hpp"
#include "depal/sim/eval3d.hpp"

namespace {

using namespace depal;

void run(benchmark::State& state, sim::SensorKind sensor) {
  const sim::Scenario3d s = sim::simulate_scenario(sim::SceneKind::jumbled, sensor, 3);
  const algo::ModelDatabase db = algo::build_model_database(s.models);
  const algo::Detect3dConfig config = sim::detection_config_for(s);
  algo::Detect3dTimings sum;
  double boxes = 0.0, evidence_tests = 0.0;
  for (auto _ : state) {
    const algo::Detect3dResult r = algo::detect_boxes(s.cloud, db, config);
    const algo::Detect3dTimings& t = r.timing;
    sum.filter += t.filter;
    sum.edges_rows += t.edges_rows;
    sum.edges_cols += t.edges_cols;
    sum.components += t.components;
    sum.lines += t.lines;
    sum.vertices += t.vertices;
    sum.regions += t.regions;
    sum.recognition += t.recognition;
    sum.rotate += t.rotate;
    sum.refine += t.refine;
    boxes += static_cast<double>(r.boxes.size());
    evidence_tests += static_cast<double>(r.recognition.evidence_tests);
    benchmark::DoNotOptimize(r.boxes.data());
  }
  const double n = static_cast<double>(state.iterations());
  state.counters["filter_ms"] = sum.filter / n;
  state.counters["edges_rows_ms"] = sum.edges_rows / n;
  state.counters["edges_cols_ms"] = sum.edges_cols / n;
  state.counters["components_ms"] = sum.components / n;
  state.counters["lines_ms"] = sum.lines / n;
  state.counters["vertices_ms"] = sum.vertices / n;
  state.counters["regions_ms"] = sum.regions / n;
  state.counters["recognition_ms"] = sum.recognition / n;
  state.counters["rotate_ms"] = sum.rotate / n;
  state.counters["refine_ms"] = sum.refine / n;
  state.counters["boxes"] = boxes / n;
  state.counters["evidence_tests"] = evidence_tests / n;
  state.SetLabel(std::to_string(s.cloud.width) + "x" + std::to_string(s.cloud.height));
}

void BM_Detect3d_Sweep151x401(benchmark::State& state) {
  run(state, sim::SensorKind::sweep);
}
BENCHMARK(BM_Detect3d_Sweep151x401)
    ->Unit(benchmark::kMillisecond)
    ->MeasureProcessCPUTime()
    ->UseRealTime();

void BM_Detect3d_Camera640x480(benchmark::State& state) {
  run(state, sim::SensorKind::camera);
}
BENCHMARK(BM_Detect3d_Camera640x480)
    ->Unit(benchmark::kMillisecond)
    ->MeasureProcessCPUTime()
    ->UseRealTime();

}  // namespace

namespace {

// Recognition alone (recognise_boxes on the features and face regions of the clouds above,
// computed once), on two threads (arg 1) or serial (arg 0). The CPU column is the calling
// (deciding) thread's CPU time: on an idle machine its critical path; the Time column the wall
// time, which on a loaded machine mostly measures waiting for a core.
void recognition(benchmark::State& state, sim::SensorKind sensor) {
  const sim::Scenario3d s = sim::simulate_scenario(sim::SceneKind::jumbled, sensor, 3);
  const algo::ModelDatabase db = algo::build_model_database(s.models);
  algo::Detect3dConfig config = sim::detection_config_for(s);
  config.recognition.parallel = state.range(0) != 0;
  const algo::Detect3dResult f = algo::detect_features(s.cloud, config);
  // The simulated clouds are z up: the detection frame is the cloud frame.
  const algo::SensorRays rays = config.rays_cloud.kind == algo::SensorRays::Kind::kParallel
                                    ? algo::SensorRays::parallel(-Vec3::UnitZ())
                                    : config.rays_cloud;
  const algo::FaceRegionResult regions =
      algo::find_face_regions(f.cloud_detect, f.edges, config.regions);
  double tests = 0.0;
  for (auto _ : state) {
    const algo::RecognitionResult r = algo::recognise_boxes(f.cloud_detect, f.vertices, db, rays,
                                                            config.recognition, regions.regions);
    tests += static_cast<double>(r.evidence_tests);
    benchmark::DoNotOptimize(r.boxes.data());
  }
  state.counters["evidence_tests"] = tests / static_cast<double>(state.iterations());
}

void BM_Recognition_Sweep151x401(benchmark::State& state) {
  recognition(state, sim::SensorKind::sweep);
}
BENCHMARK(BM_Recognition_Sweep151x401)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

void BM_Recognition_Camera640x480(benchmark::State& state) {
  recognition(state, sim::SensorKind::camera);
}
BENCHMARK(BM_Recognition_Camera640x480)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

}  // namespace
