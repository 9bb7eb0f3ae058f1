// 2D layer-mode perception timing: the scan-line core on 401-beam LMS200 scans of simulated
// layers, with the per-stage split of the paper's Table 2 reported as counters (microseconds).

#include <benchmark/benchmark.h>

#include "depal/algorithms/scan_line.hpp"
#include "depal/sim/layer_scene.hpp"

namespace {

using namespace depal;

/// A fixed set of simulated layer scans (different sizes, yaws, gaps, distances).
const std::vector<std::vector<Vec2>>& scans() {
  static const std::vector<std::vector<Vec2>> all = [] {
    std::vector<std::vector<Vec2>> out;
    for (const auto& s : sim::simulate_layer_scans(sim::LayerScanSetConfig{.seed = 11, .count = 50})) {
      std::vector<Vec2> pts;
      for (const auto& b : s.scan.beams)
        if (b.valid()) pts.push_back(b.point_sensor());
      out.push_back(std::move(pts));
    }
    return out;
  }();
  return all;
}

void run(benchmark::State& state, algo::SegmentationMethod method) {
  algo::ScanLineConfig cfg;
  cfg.method = method;
  algo::ScanLineWorkspace ws;
  algo::ScanLineResult r;
  algo::ScanLineTimings sum;
  size_t i = 0;
  for (auto _ : state) {
    const auto& pts = scans()[i++ % scans().size()];
    algo::segment_scan_line(pts, cfg, ws, r);
    benchmark::DoNotOptimize(r.segments.data());
    sum.quality_us += r.timing.quality_us;
    sum.split_us += r.timing.split_us;
    sum.approximation_us += r.timing.approximation_us;
    sum.merge_us += r.timing.merge_us;
    sum.edges_us += r.timing.edges_us;
  }
  const double n = static_cast<double>(state.iterations());
  state.counters["quality_us"] = sum.quality_us / n;
  state.counters["split_us"] = sum.split_us / n;
  state.counters["approx_us"] = sum.approximation_us / n;
  state.counters["merge_us"] = sum.merge_us / n;
  state.counters["edges_us"] = sum.edges_us / n;
}

void BM_ScanLinePaper(benchmark::State& state) { run(state, algo::SegmentationMethod::kPaper); }
void BM_ScanLineRobust(benchmark::State& state) { run(state, algo::SegmentationMethod::kRobust); }

BENCHMARK(BM_ScanLinePaper)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_ScanLineRobust)->Unit(benchmark::kMicrosecond);

}  // namespace
