// PCD I/O and the support-plane (up) estimate on a 640 x 480 camera-like cloud: a tilted table
// plane 0.6 .. 1.4 m away with Kinect-like depth steps, 40 % of the pixels off the plane.

#include <benchmark/benchmark.h>

#include <random>

#include "depal/algorithms/support_plane.hpp"
#include "depal/interfaces/pcd.hpp"

namespace {

using namespace depal;

const OrganizedCloud& camera_cloud() {
  static const OrganizedCloud cloud = [] {
    OrganizedCloud c;
    c.width = 640;
    c.height = 480;
    std::mt19937 rng(1);
    std::normal_distribution<double> noise(0.0, 2.0);
    const Vec3 n = Vec3(0, -0.8, -0.6).normalized();  // table normal toward the camera
    for (int r = 0; r < c.height; ++r)
      for (int k = 0; k < c.width; ++k) {
        const Vec3 ray((k - 319.5) / 525.0, (r - 239.5) / 525.0, 1.0);
        const double t = -600.0 / n.dot(ray);  // plane n.p = -600 mm
        const bool on_plane = (k / 64 + r / 48) % 5 != 0 && (r * 640 + k) % 7 != 0;
        const double z = on_plane && t > 0 ? t * ray.z() : 700.0 + (k % 97);
        c.points_mm.push_back(std::round((z + noise(rng)) / 3.0) * 3.0 * ray);
      }
    return c;
  }();
  return cloud;
}

void BM_PcdParse(benchmark::State& state) {
  const auto encoding = static_cast<io::PcdEncoding>(state.range(0));
  const std::string bytes = io::format_pcd(io::to_pcd(camera_cloud()), encoding);
  for (auto _ : state) benchmark::DoNotOptimize(io::parse_pcd(bytes, "bench.pcd"));
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations() * bytes.size()));
}
BENCHMARK(BM_PcdParse)->Arg(0)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond);

void BM_PcdFormat(benchmark::State& state) {
  const auto encoding = static_cast<io::PcdEncoding>(state.range(0));
  const io::PcdCloud raw = io::to_pcd(camera_cloud());
  for (auto _ : state) benchmark::DoNotOptimize(io::format_pcd(raw, encoding));
}
BENCHMARK(BM_PcdFormat)->Arg(0)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond);

void BM_SupportPlane640x480(benchmark::State& state) {
  const OrganizedCloud& c = camera_cloud();
  for (auto _ : state) benchmark::DoNotOptimize(algo::estimate_support_plane(c));
}
BENCHMARK(BM_SupportPlane640x480)->Unit(benchmark::kMillisecond);

}  // namespace
