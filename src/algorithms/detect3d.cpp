#include "depal/algorithms/detect3d.hpp"

#include <chrono>
#include <future>
#include <limits>
#include <stdexcept>
#include <utility>

#include "depal/algorithms/split_rows.hpp"
#include "depal/algorithms/support_plane.hpp"

namespace depal::algo {

namespace {

using Clock = std::chrono::steady_clock;

double ms_since(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

// Refuses the boxes whose refinement found their grasp normal not fixed by the data (after every
// hypothesis was decided: what they cover was tried by nothing else, and nothing else is tried),
// recording the refusal on the hypothesis each was verified from.
void refuse_unfixed_normals(Detect3dResult& out) {
  size_t kept = 0;
  for (size_t i = 0; i < out.boxes.size(); ++i) {
    if (out.refinements[i].normal_not_fixed) {
      const int record = out.boxes[i].trace_record;
      if (record >= 0)
        out.recognition.trace[static_cast<size_t>(record)].rejection = Rejection::kNormalNotFixed;
      ++out.recognition.rejections[static_cast<size_t>(Rejection::kNormalNotFixed)];
      ++out.recognition.refused;
      continue;
    }
    out.boxes[kept] = std::move(out.boxes[i]);
    out.refinements[kept] = std::move(out.refinements[i]);
    ++kept;
  }
  out.boxes.resize(kept);
  out.refinements.resize(kept);
}

}  // namespace

Detect3dConfig Detect3dConfig::sweep() {
  Detect3dConfig c;
  c.edges.scan.resolution_mm = 1.0;
  c.edges.scan.random_error_mm = 5.0;
  // The LMS beam's 0.25 deg divergence (sim::SweepConfig::default_lms), a pixel's range the mean
  // over 5 sub-rays across it, each standing for a fifth of the footprint: 0.25 * 5 / 4 wide.
  c.refinement.footprint_half_deg = 0.15625;
  // Edge points on faces tilted up to 5 deg (the side-face rule keeps the footprints that a
  // tilted box's own side face takes): eval3d --count 60 sweep jumbled yaw p95 0.41-0.53 deg at
  // 2 deg -> 0.32-0.39 on six seeds (docs/detect3d.md). A 6.6 deg tray once got 2.8 deg of yaw.
  c.refinement.edge_point_max_tilt_deg = 5.0;
  // The grasp normal from the face and the sides the oblique beams see: eval3d --count 60 sweep
  // jumbled normal max 1.20 -> 0.88 (seed 1), 1.57 -> 0.76 deg (7001), p95 down on six seeds;
  // sides from 12 points (20: the default): 0.94 -> 0.47 (5001), 0.80 -> 0.57 deg (9001).
  c.refinement.side_planes = true;
  c.refinement.min_side_points = 12;
  // A box whose grasp normal the data fix only to a standard error above 0.4 deg is refused
  // (the 1 deg bar at 2.5 of them): D's 250 x 100 mm faces alone, 0.45-0.6 deg (docs/detect3d.md).
  c.refinement.max_normal_sigma_deg = 0.4;
  c.refinement.edge_yaw_max_sigma_deg = 0.3;
  return c;
}

Detect3dConfig Detect3dConfig::camera() {
  Detect3dConfig c;
  c.rays_cloud = SensorRays::central(Vec3::Zero());
  // Kinect-like noise (sim::CameraConfig defaults; real Kinect / Xtion figures are alike): the
  // disparity step is 3.2 mm at 1 m (12.7 mm at 2 m), the 1-sigma error 0.5 mm + 1.4 mm at 1 m,
  // both growing with the square of the range. A chord between two quantised, noisy end points
  // is off by up to ~R + E, so the split threshold is at least 2 (R + E) (as for the layer scans).
  c.edges.scan.resolution_mm = 0.0;
  c.edges.scan.random_error_mm = 0.5;
  c.edges.noise.resolution_per_m2 = 3.2;
  c.edges.noise.random_error_per_m2 = 1.425;
  c.edges.scan.split_floor_errors = 2.0;
  // The jump threshold follows the noise (RangeNoise::jump_errors); this floor only matters
  // within ~1.2 m (tabletop captures such as mOSD: ~10 mm of noise threshold at 0.8 m).
  c.edges.min_jump_mm = 15.0;
  c.filter.jump_mm = 25.0;
  // Image tests at a camera's noise (2 m: 12.7 mm disparity steps, 6 mm sigma): two pixels of
  // one plane differ by up to ~40 mm, a plane fit has ~7 mm rms.
  c.recognition.evidence.side_step_mm = 45.0;
  c.recognition.evidence.surface_tolerance_mm = 25.0;
  c.recognition.max_plane_rms_mm = 12.0;
  // A camera pixel samples its centre only: a narrow joint between touching boxes is not seen,
  // so a seam line crossed cleanly proves nothing.
  c.recognition.seam_min_decisive = 0;
  // Face regions (the second hypothesis source) as on the sweep: the region settings (15 mm
  // between 4-neighbours, plane rms <= 8 mm) hold at the camera's noise (2 m: 12.7 mm disparity
  // steps, so neighbours of one face differ by 0 or one step; plane rms ~5.4 mm); the image tests
  // at the camera's noise decide as for the vertex hypotheses.
  c.face_regions = true;
  // The final refinement's tolerances are the sweep's; not tuned for camera noise yet.
  c.refine = false;
  // Sides hidden by an occluder: measured on the sweep only (on the camera the rule found more
  // boxes, 0 false, but their grasp positions were not checked against the 5 mm bar).
  c.recognition.hidden_sides = false;
  // Between a face and the surface below it lies the box's own side face, seen obliquely or
  // (grazing) not at all.
  c.recognition.evidence.side_descent_px = 40;
  // No return beyond 75 deg incidence (sim::CameraConfig::max_incidence_deg): a gap of a few
  // pixels between two boxes of one height shows as a band of no-return pixels (its walls at
  // grazing incidence), which backs the sides where such a gap explains it.
  c.recognition.evidence.no_return_incidence_deg = 75.0;
  c.lines.link_radius_px = 2;
  // Line inliers within 3 noise steps (R + E) at the line's range, not 15 mm: ~8 mm at 0.7 m,
  // where 15 mm let a line take ~11 px of each edge meeting it at a corner; the freed ends of
  // those edges are fitted as pieces of their own, and 30 mm (>= 8 px within 1.8 m) is long
  // enough for a corner's edge: the sides of a top face seen end-on are 30-40 mm of line.
  c.lines.inlier_errors = 3.0;
  c.lines.split_pieces = true;
  c.lines.min_length_mm = 30.0;
  c.lines.robust.max_pair_distance_mm = 120.0;
  // Lines of a real corner pass within 3 noise steps (R + E, as for jumps) of each other: 7 mm at
  // 0.6 m, 10 mm at 0.8 m (mOSD's tabletop range, where the fixed 20 mm let noise lines pair up
  // into vertices off any object boundary); from 1.2 m on the fixed 20 mm bound applies.
  c.vertices.line_distance_errors = 3.0;
  // The 3D vertex may lie up to max_end_gap_mm (70 mm) beyond the last pixel of a dotted camera
  // edge: ~40 px at 0.9 m with a Kinect's ~525 px focal length.
  c.vertex_pixel_window_px = 40;
  // Its pixel must not see past it by more than 3 noise steps (as for jumps): ~10 mm at 0.8 m.
  c.vertex_pixel_behind_errors = 3.0;
  return c;
}

namespace {

// The sensor's rays in the detection frame.
SensorRays detection_rays(const Detect3dConfig& config, const Iso3& T_detect_cloud) {
  return config.rays_cloud.kind == SensorRays::Kind::kParallel
             ? SensorRays::parallel(-Vec3::UnitZ())
             : config.rays_cloud.transformed(T_detect_cloud);
}

// Rotation to z up, mixed-pixel filter and edges: the stages every later one reads.
Detect3dResult detect_edges(const OrganizedCloud& cloud, const Detect3dConfig& config,
                            RangeEdgeConfig& ec) {
  if (!(config.up_cloud.norm() > 1e-9) || !config.up_cloud.allFinite())
    throw std::invalid_argument("detect: the up vector must be finite and non-zero");
  Detect3dResult out;
  auto t0 = Clock::now();
  out.T_detect_cloud.linear() = rotation_to_z_up(config.up_cloud);
  OrganizedCloud rotated;
  rotated.width = cloud.width;
  rotated.height = cloud.height;
  rotated.label = cloud.label;
  const Mat3 R = out.T_detect_cloud.linear();
  // Up is +z already: a plain copy. (Filtering the input straight into a fresh copy, with the
  // filter's own const& overload, measured no faster in the pipeline: 15-18 -> 17-20 ms wall
  // of rotation + filter on the camera cloud at load ~5.5.)
  const bool identity = R == Mat3::Identity();
  const size_t n = cloud.points_mm.size();
  rotated.points_mm.resize(n);
  // Two halves of the rows on two threads; a cloud whose size does not match its width and
  // height (refused by the filter below) as one row.
  const bool rows_fit = cloud.width > 0 && cloud.height > 0 &&
                        n == static_cast<size_t>(cloud.width) * static_cast<size_t>(cloud.height);
  const size_t w = rows_fit ? static_cast<size_t>(cloud.width) : n;
  split_rows(rows_fit ? cloud.height : 1,
             split_worthwhile(config.filter.parallel, static_cast<long>(n)),
             [&](int r0, int r1, int) {
               const Vec3* in = cloud.points_mm.data();
               Vec3* to = rotated.points_mm.data();
               for (size_t i = static_cast<size_t>(r0) * w; i < static_cast<size_t>(r1) * w; ++i)
                 to[i] = identity ? in[i] : Vec3(R * in[i]);
             });
  out.timing.rotate = ms_since(t0);
  auto filtered = filter_range_image(std::move(rotated), config.filter);
  out.valid_pixels = filtered.valid_out;
  out.mixed_removed = filtered.mixed_removed;
  out.spikes_removed = filtered.spikes_removed;
  out.isolated_removed = filtered.isolated_removed;
  out.timing.filter = filtered.time_us / 1000.0;
  out.cloud_detect = std::move(filtered.cloud);

  ec = config.edges;
  ec.rays = detection_rays(config, out.T_detect_cloud);
  auto edges = detect_range_edges(out.cloud_detect, ec);
  out.lines_scanned = edges.lines_scanned;
  out.jump_pixels = edges.jump_pixels;
  out.crease_pixels = edges.crease_pixels;
  out.timing.edges_rows = edges.rows_us / 1000.0;
  out.timing.edges_cols = edges.cols_us / 1000.0;
  out.edges = std::move(edges.map);
  return out;
}

// Edge lines and vertices of `out` (after detect_edges with the edge settings `ec`).
void detect_lines_and_vertices(Detect3dResult& out, const Detect3dConfig& config,
                               const RangeEdgeConfig& ec) {
  EdgeLineConfig lc = config.lines;
  lc.noise_mm = ec.scan.resolution_mm + ec.scan.random_error_mm;
  lc.noise_per_m2 = ec.noise.resolution_per_m2 + ec.noise.random_error_per_m2;
  lc.rays = ec.rays;
  auto lines = extract_edge_lines(out.cloud_detect, out.edges, lc);
  out.components = lines.components;
  out.small_components = lines.small_components;
  out.timing.components = lines.components_us / 1000.0;
  out.timing.lines = lines.fit_us / 1000.0;
  out.lines = std::move(lines.lines);

  VertexConfig vc = config.vertices;
  vc.noise_mm = lc.noise_mm;
  vc.noise_per_m2 = lc.noise_per_m2;
  vc.rays = ec.rays;
  auto vertices = detect_vertices(out.lines, vc);
  out.vertex_candidates = vertices.candidates;
  out.vertices = std::move(vertices.vertices);
  if (config.vertex_pixel_window_px > 0) {
    for (SceneVertex& v : out.vertices) {
      double max_behind = std::numeric_limits<double>::infinity();
      if (config.vertex_pixel_behind_errors > 0.0) {
        const double r2 = (v.position - ec.rays.origin_for(v.position)).squaredNorm() * 1e-6;
        max_behind = config.vertex_pixel_behind_errors * (vc.noise_mm + vc.noise_per_m2 * r2);
      }
      if (const auto px = pixel_nearest_ray(out.cloud_detect, ec.rays, v.position, v.pixel,
                                            config.vertex_pixel_window_px, max_behind))
        v.pixel = *px;
    }
  }
  out.timing.vertices = vertices.time_us / 1000.0;
}

}  // namespace

Detect3dResult detect_features(const OrganizedCloud& cloud, const Detect3dConfig& config) {
  const auto t_total = Clock::now();
  RangeEdgeConfig ec;
  Detect3dResult out = detect_edges(cloud, config, ec);
  detect_lines_and_vertices(out, config, ec);
  out.timing.total = ms_since(t_total);
  return out;
}

Detect3dResult detect_boxes(const OrganizedCloud& cloud, const ModelDatabase& db,
                            const Detect3dConfig& config) {
  const auto t_total = Clock::now();
  RangeEdgeConfig ec;
  Detect3dResult out = detect_edges(cloud, config, ec);
  // The face regions read only the filtered cloud and the edges, as the lines, the vertices and
  // the vertex hypotheses do: they run on a second thread meanwhile (everything only reads
  // `out`'s cloud and edges until they are found); recognition waits for them only before its
  // region hypotheses.
  if (config.face_regions) {
    const std::shared_future<FaceRegionResult> regions =
        std::async(std::launch::async, [&] {
          return find_face_regions(out.cloud_detect, out.edges, config.regions);
        }).share();
    detect_lines_and_vertices(out, config, ec);
    out.recognition =
        recognise_boxes(out.cloud_detect, out.vertices, db, ec.rays, config.recognition, regions);
    out.regions = regions.get().regions;
    out.timing.regions = regions.get().time_us / 1000.0;
  } else {
    detect_lines_and_vertices(out, config, ec);
    out.recognition =
        recognise_boxes(out.cloud_detect, out.vertices, db, ec.rays, config.recognition);
  }
  out.timing.recognition = out.recognition.time_us / 1000.0;
  out.boxes = std::move(out.recognition.boxes);
  out.recognition.boxes.clear();
  if (config.refine) {
    const auto t0 = Clock::now();
    out.refinements = refine_detected_boxes(out.cloud_detect, ec.rays, config.refinement, out.boxes,
                                            &cloud, out.T_detect_cloud.linear());
    refuse_unfixed_normals(out);
    out.timing.refine = ms_since(t0);
  }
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
