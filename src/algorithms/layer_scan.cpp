#include "depal/algorithms/layer_scan.hpp"

#include <chrono>
#include <cmath>
#include <limits>

namespace depal::algo {

LayerScanConfig LayerScanConfig::for_method(SegmentationMethod method) {
  LayerScanConfig c;
  c.segmentation.method = method;
  c.corners.method = method;
  const double r = c.segmentation.resolution_mm, e = c.segmentation.random_error_mm;
  c.corners.max_jump_mm = 2.0 * (r + e);
  c.corners.range_sigma_mm = std::sqrt(e * e + r * r / 12.0);
  // Layer scans: boxes of >= 60 mm sides put a 90-degree apex >= 42 mm off the chord, so a
  // high split threshold costs no corner and keeps 10 mm quantisation from splitting faces.
  c.segmentation.split_sigmas = 5.0;
  c.segmentation.split_floor_errors = 2.0;
  return c;
}

void analyse_layer_scan(const PolarScan& scan, const LayerScanConfig& config,
                        ScanLineWorkspace& workspace, LayerScanResult& out) {
  using Clock = std::chrono::steady_clock;
  const auto t0 = Clock::now();
  // Beam::point_sensor() without its two trigonometric calls per beam: the unit directions are
  // cached by angle (a scanner's beams keep their angles from scan to scan).
  const size_t n = scan.beams.size();
  if (workspace.beam_angle.size() != n) {
    workspace.beam_angle.assign(n, std::numeric_limits<double>::quiet_NaN());
    workspace.beam_direction.resize(n);
  }
  out.points_sensor.resize(n);
  out.beam_index.resize(n);
  out.range_mm.resize(n);
  // Branch-free: every beam's point is written at the next free slot, which only a valid beam
  // keeps (an invalid beam's NaN point is overwritten by the next one).
  const Beam* beams = scan.beams.data();
  double* cached_angle = workspace.beam_angle.data();
  Vec2* direction = workspace.beam_direction.data();
  Vec2* points = out.points_sensor.data();
  int* index = out.beam_index.data();
  double* range = out.range_mm.data();
  size_t count = 0;
  for (size_t i = 0; i < n; ++i) {
    const Beam& beam = beams[i];
    if (cached_angle[i] != beam.angle_rad) {  // NaN at first: always computed then
      cached_angle[i] = beam.angle_rad;
      direction[i] = Vec2(std::cos(beam.angle_rad), std::sin(beam.angle_rad));
    }
    points[count] = beam.range_mm * direction[i];
    index[count] = static_cast<int>(i);
    range[count] = beam.range_mm;
    count += beam.valid();
  }
  out.points_sensor.resize(count);
  out.beam_index.resize(count);
  out.range_mm.resize(count);
  const auto t1 = segment_scan_line(out.points_sensor, out.range_mm, config.segmentation, workspace,
                                    out.segmentation);
  detect_corners(out.points_sensor, out.segmentation, config.corners, out.corners,
                 &out.refused_corners);
  const auto t2 = Clock::now();
  out.corners_us = std::chrono::duration<double, std::micro>(t2 - t1).count();
  out.total_us = std::chrono::duration<double, std::micro>(t2 - t0).count();
}

LayerScanResult analyse_layer_scan(const PolarScan& scan, const LayerScanConfig& config) {
  ScanLineWorkspace ws;
  LayerScanResult out;
  analyse_layer_scan(scan, config, ws, out);
  return out;
}

}  // namespace depal::algo
