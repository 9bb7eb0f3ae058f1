// 2D layer-mode perception timing on 401-beam LMS200 scans of simulated layers, with the layer
// configurations of `depal scan2d` (LayerScanConfig::for_method):
//   BM_LayerScan*: the whole core per scan (beams to points, segmentation, corners), the figure
//                  of the speed bar;
//   BM_ScanLine*:  the segmentation alone on the scans' points (Table 2's "edge detector");
//   BM_CornersRobust: the robust corner stage alone on the scans' segmentations.
// The per-stage split of the paper's Table 2 is reported as counters (mean microseconds of
// wall clock per scan): quality, split, approx(imation), merge, edges; BM_LayerScan* adds
// points (beams to points) and corners.

#include <benchmark/benchmark.h>

#include "depal/algorithms/layer_scan.hpp"
#include "depal/sim/layer_scene.hpp"

namespace {

using namespace depal;

/// A fixed set of simulated layer scans (different sizes, yaws, gaps, distances).
const std::vector<sim::LayerScanSample>& samples() {
  static const auto all =
      sim::simulate_layer_scans(sim::LayerScanSetConfig{.seed = 11, .count = 50});
  return all;
}

void run(benchmark::State& state, algo::SegmentationMethod method, bool whole_core) {
  const auto cfg = algo::LayerScanConfig::for_method(method);
  // The segmentation-only variant reuses the points (and ranges) of a first pass over the scans.
  std::vector<std::vector<Vec2>> points;
  std::vector<std::vector<double>> ranges;
  algo::ScanLineWorkspace ws;
  algo::LayerScanResult r;
  for (const auto& s : samples()) {
    algo::analyse_layer_scan(s.scan, cfg, ws, r);
    points.push_back(r.points_sensor);
    ranges.push_back(r.range_mm);
  }
  algo::ScanLineTimings sum;
  double points_us = 0.0, corners_us = 0.0;
  size_t i = 0;
  for (auto _ : state) {
    const size_t k = i++ % samples().size();
    if (whole_core) {
      algo::analyse_layer_scan(samples()[k].scan, cfg, ws, r);
      benchmark::DoNotOptimize(r.corners.data());
      corners_us += r.corners_us;
      points_us += r.total_us - r.corners_us - r.segmentation.timing.total_us;
    } else {
      algo::segment_scan_line(points[k], ranges[k], cfg.segmentation, ws, r.segmentation);
      benchmark::DoNotOptimize(r.segmentation.segments.data());
    }
    const algo::ScanLineTimings& t = r.segmentation.timing;
    sum.quality_us += t.quality_us;
    sum.split_us += t.split_us;
    sum.approximation_us += t.approximation_us;
    sum.merge_us += t.merge_us;
    sum.edges_us += t.edges_us;
  }
  const double n = static_cast<double>(state.iterations());
  state.counters["quality_us"] = sum.quality_us / n;
  state.counters["split_us"] = sum.split_us / n;
  state.counters["approx_us"] = sum.approximation_us / n;
  state.counters["merge_us"] = sum.merge_us / n;
  state.counters["edges_us"] = sum.edges_us / n;
  if (whole_core) {
    state.counters["points_us"] = points_us / n;
    state.counters["corners_us"] = corners_us / n;
  }
}

void BM_LayerScanPaper(benchmark::State& state) {
  run(state, algo::SegmentationMethod::kPaper, true);
}
void BM_LayerScanRobust(benchmark::State& state) {
  run(state, algo::SegmentationMethod::kRobust, true);
}
void BM_ScanLinePaper(benchmark::State& state) {
  run(state, algo::SegmentationMethod::kPaper, false);
}
void BM_ScanLineRobust(benchmark::State& state) {
  run(state, algo::SegmentationMethod::kRobust, false);
}

/// The robust corner stage alone (detect_corners on the scans' segmentations): its CPU time,
/// which the wall-clock corners_us counter of BM_LayerScanRobust inflates under load.
void BM_CornersRobust(benchmark::State& state) {
  const auto cfg = algo::LayerScanConfig::for_method(algo::SegmentationMethod::kRobust);
  algo::ScanLineWorkspace ws;
  std::vector<algo::LayerScanResult> scans(samples().size());
  for (size_t k = 0; k < scans.size(); ++k)
    algo::analyse_layer_scan(samples()[k].scan, cfg, ws, scans[k]);
  std::vector<algo::Corner> corners;
  std::vector<algo::RefusedCorner> refused;
  size_t i = 0;
  for (auto _ : state) {
    const algo::LayerScanResult& r = scans[i++ % scans.size()];
    algo::detect_corners(r.points_sensor, r.segmentation, cfg.corners, corners, &refused);
    benchmark::DoNotOptimize(corners.data());
  }
}

BENCHMARK(BM_LayerScanPaper)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_LayerScanRobust)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_ScanLinePaper)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_ScanLineRobust)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_CornersRobust)->Unit(benchmark::kMicrosecond);

}  // namespace
