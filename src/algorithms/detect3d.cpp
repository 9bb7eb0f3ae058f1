#include "depal/algorithms/detect3d.hpp"

#include <chrono>
#include <stdexcept>
#include <utility>

#include "depal/algorithms/support_plane.hpp"

namespace depal::algo {

namespace {

using Clock = std::chrono::steady_clock;

double ms_since(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

}  // namespace

Detect3dConfig Detect3dConfig::sweep() {
  Detect3dConfig c;
  c.edges.scan.resolution_mm = 1.0;
  c.edges.scan.random_error_mm = 5.0;
  return c;
}

Detect3dConfig Detect3dConfig::camera() {
  Detect3dConfig c;
  c.rays_cloud = SensorRays::central(Vec3::Zero());
  c.edges.scan.resolution_mm = 2.0;
  c.edges.scan.random_error_mm = 4.0;
  c.filter.jump_mm = 25.0;
  c.lines.link_radius_px = 2;
  return c;
}

Detect3dResult detect_boxes(const OrganizedCloud& cloud, const ModelDatabase& db,
                            const Detect3dConfig& config) {
  const auto t_total = Clock::now();
  if (!(config.up_cloud.norm() > 1e-9) || !config.up_cloud.allFinite())
    throw std::invalid_argument("detect: the up vector must be finite and non-zero");
  Detect3dResult out;
  auto t0 = Clock::now();
  out.T_detect_cloud.linear() = rotation_to_z_up(config.up_cloud);
  OrganizedCloud rotated;
  rotated.width = cloud.width;
  rotated.height = cloud.height;
  rotated.points_mm.resize(cloud.points_mm.size());
  const Mat3 R = out.T_detect_cloud.linear();
  for (size_t i = 0; i < cloud.points_mm.size(); ++i) rotated.points_mm[i] = R * cloud.points_mm[i];
  const SensorRays rays = config.rays_cloud.kind == SensorRays::Kind::kParallel
                              ? SensorRays::parallel(-Vec3::UnitZ())
                              : config.rays_cloud.transformed(out.T_detect_cloud);
  out.timing.rotate = ms_since(t0);

  auto filtered = filter_range_image(std::move(rotated), config.filter);
  out.valid_pixels = filtered.valid_out;
  out.mixed_removed = filtered.mixed_removed;
  out.spikes_removed = filtered.spikes_removed;
  out.isolated_removed = filtered.isolated_removed;
  out.timing.filter = filtered.time_us / 1000.0;
  out.cloud_detect = std::move(filtered.cloud);

  RangeEdgeConfig ec = config.edges;
  ec.rays = rays;
  auto edges = detect_range_edges(out.cloud_detect, ec);
  out.lines_scanned = edges.lines_scanned;
  out.jump_pixels = edges.jump_pixels;
  out.crease_pixels = edges.crease_pixels;
  out.timing.edges_rows = edges.rows_us / 1000.0;
  out.timing.edges_cols = edges.cols_us / 1000.0;
  out.edges = std::move(edges.map);

  auto lines = extract_edge_lines(out.cloud_detect, out.edges, config.lines);
  out.components = lines.components;
  out.small_components = lines.small_components;
  out.timing.components = lines.components_us / 1000.0;
  out.timing.lines = lines.fit_us / 1000.0;
  out.lines = std::move(lines.lines);

  auto vertices = detect_vertices(out.lines, config.vertices);
  out.vertex_candidates = vertices.candidates;
  out.timing.vertices = vertices.time_us / 1000.0;
  out.vertices = std::move(vertices.vertices);

  out.recognition = recognise_boxes(out.cloud_detect, out.vertices, db, rays, config.recognition);
  out.timing.recognition = out.recognition.time_us / 1000.0;
  out.boxes = std::move(out.recognition.boxes);
  out.recognition.boxes.clear();
  out.chosen = choose_grasp(out.boxes, config.grasp);
  // Back to the cloud frame.
  const Iso3 T_cloud_detect = out.T_detect_cloud.inverse();
  for (DetectedBox& b : out.boxes) {
    b.box.T_world_box = T_cloud_detect * b.box.T_world_box;
    b.grasp_position = T_cloud_detect * b.grasp_position;
    b.grasp_normal = T_cloud_detect.linear() * b.grasp_normal;
  }
  out.timing.total = ms_since(t_total);
  return out;
}

}  // namespace depal::algo
