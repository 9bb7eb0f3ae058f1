#include "depal/sim/camera3d.hpp"

#include <cmath>
#include <limits>
#include <random>
#include <stdexcept>
#include <string>
#include <utility>

namespace depal::sim {

namespace {

/// Depth along the optical axis of the first hit of a camera-frame ray (NaN: no hit).
struct IdealPixel {
  double depth = std::numeric_limits<double>::quiet_NaN();
  double cos_incidence = 0.0;
  int what = kGroundHit;
  bool valid() const { return std::isfinite(depth); }
};

}  // namespace

Iso3 CameraConfig::default_pose() {
  Iso3 T = Iso3::Identity();
  T.linear().col(0) = Vec3::UnitX();
  T.linear().col(1) = -Vec3::UnitY();
  T.linear().col(2) = -Vec3::UnitZ();
  T.translation() = Vec3(0.0, 0.0, 2000.0);
  return T;
}

void CameraConfig::validate() const {
  auto fail = [](const std::string& what) { throw std::invalid_argument("CameraConfig: " + what); };
  const CameraIntrinsics& k = intrinsics;
  if (k.width < 1 || k.height < 1 || k.width > 10000 || k.height > 10000)
    fail("image size must be 1..10000");
  if (!(k.fx > 0.0) || !(k.fy > 0.0) || !std::isfinite(k.fx) || !std::isfinite(k.fy))
    fail("fx, fy must be > 0");
  if (!std::isfinite(k.cx) || !std::isfinite(k.cy)) fail("cx, cy must be finite");
  if (!T_world_camera.matrix().allFinite() ||
      !(T_world_camera.linear().transpose() * T_world_camera.linear())
           .isApprox(Mat3::Identity(), 1e-9))
    fail("T_world_camera must be rigid");
  if (!(min_depth_mm >= 0.0 && max_depth_mm > min_depth_mm))
    fail("need 0 <= min_depth < max_depth");
  if (!(noise_base_mm >= 0.0 && noise_k_per_mm >= 0.0)) fail("noise parameters must be >= 0");
  if (!(disparity_baseline_mm >= 0.0 && disparity_step_px >= 0.0))
    fail("disparity parameters must be >= 0");
  if (!(max_incidence_deg > 0.0 && max_incidence_deg <= 90.0)) fail("max_incidence_deg in (0, 90]");
  if (!(edge_threshold_mm > 0.0)) fail("edge_threshold_mm must be > 0");
  if (footprint_samples < 1 || footprint_samples > 16) fail("footprint_samples in 1..16");
  if (!(footprint_scale > 0.0)) fail("footprint_scale must be > 0");
  if (!(min_return_fraction > 0.0 && min_return_fraction <= 1.0))
    fail("min_return_fraction in (0, 1]");
  if (!(dropout_probability >= 0.0 && dropout_probability <= 1.0))
    fail("dropout_probability in [0, 1]");
}

CameraSensor::CameraSensor(CameraConfig config) : config_(std::move(config)) {
  config_.validate();
}

Vec3 CameraSensor::ray_camera(double u, double v) const {
  const CameraIntrinsics& k = config_.intrinsics;
  return Vec3((u - k.cx) / k.fx, (v - k.cy) / k.fy, 1.0).normalized();
}

std::optional<Vec2> CameraSensor::project(const Vec3& p_world) const {
  const Vec3 p = config_.T_world_camera.inverse() * p_world;
  if (!(p.z() > 0.0)) return std::nullopt;
  const CameraIntrinsics& k = config_.intrinsics;
  return Vec2(k.fx * p.x() / p.z() + k.cx, k.fy * p.y() / p.z() + k.cy);
}

std::optional<Vec3> CameraSensor::viewpoint(const Vec3& p_world) const {
  const auto uv = project(p_world);
  if (!uv) return std::nullopt;
  const CameraIntrinsics& k = config_.intrinsics;
  if (uv->x() < -0.5 || uv->y() < -0.5 || uv->x() > k.width - 0.5 || uv->y() > k.height - 0.5)
    return std::nullopt;
  const double depth = (config_.T_world_camera.inverse() * p_world).z();
  if (depth < config_.min_depth_mm || depth > config_.max_depth_mm) return std::nullopt;
  return config_.T_world_camera.translation();
}

CameraFrame CameraSensor::capture(const Scene& scene) const {
  const CameraIntrinsics& k = config_.intrinsics;
  const Iso3& T = config_.T_world_camera;
  const Vec3 origin = T.translation();
  const double max_range = config_.max_depth_mm * 4.0;  // generous: depth is checked afterwards
  auto cast = [&](double u, double v) {
    IdealPixel px;
    const Vec3 d_cam = ray_camera(u, v);
    const Vec3 d_world = T.linear() * d_cam;
    if (const auto hit = raycast(scene, origin, d_world, max_range)) {
      px.depth = hit->distance_mm * d_cam.z();
      px.cos_incidence = std::abs(hit->normal_world.dot(d_world));
      px.what = hit->what;
    }
    return px;
  };
  const auto idx = [&](int r, int c) {
    return static_cast<size_t>(r) * static_cast<size_t>(k.width) + static_cast<size_t>(c);
  };
  std::vector<IdealPixel> ideal(static_cast<size_t>(k.width) * static_cast<size_t>(k.height));
  for (int r = 0; r < k.height; ++r)
    for (int c = 0; c < k.width; ++c) ideal[idx(r, c)] = cast(c, r);

  CameraFrame out;
  out.T_world_camera = T;
  out.cloud.width = k.width;
  out.cloud.height = k.height;
  out.cloud.points_mm.assign(ideal.size(),
                             Vec3::Constant(std::numeric_limits<double>::quiet_NaN()));
  out.cloud.label.assign(ideal.size(), 0u);
  std::mt19937_64 rng(config_.seed);
  std::normal_distribution<double> noise(0.0, 1.0);
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  const int n = config_.footprint_samples;
  const double cos_max = std::cos(deg2rad(config_.max_incidence_deg));
  const double fb = k.fx * config_.disparity_baseline_mm;
  for (int r = 0; r < k.height; ++r) {
    for (int c = 0; c < k.width; ++c) {
      const IdealPixel& px = ideal[idx(r, c)];
      // Random numbers are drawn for every pixel so one pixel's outcome never shifts the others'.
      const double g = noise(rng);
      const double drop = uniform(rng);
      if (px.what >= 0) out.cloud.label[idx(r, c)] = static_cast<std::uint32_t>(px.what + 1);
      bool edge = false;
      for (const auto& [dr, dc] :
           {std::pair{-1, 0}, std::pair{1, 0}, std::pair{0, -1}, std::pair{0, 1}}) {
        const int rr = r + dr, cc = c + dc;
        if (rr < 0 || cc < 0 || rr >= k.height || cc >= k.width) continue;
        const IdealPixel& nb = ideal[idx(rr, cc)];
        if (nb.valid() != px.valid() ||
            (px.valid() && std::abs(nb.depth - px.depth) > config_.edge_threshold_mm))
          edge = true;
      }
      double depth = px.depth;
      if (edge && n > 1) {
        // The footprint straddles a depth edge: the return mixes the surfaces it covers.
        double sum = 0.0;
        int hits = 0;
        for (int i = 0; i < n; ++i)
          for (int j = 0; j < n; ++j) {
            const double du = config_.footprint_scale * ((j + 0.5) / n - 0.5);
            const double dv = config_.footprint_scale * ((i + 0.5) / n - 0.5);
            const IdealPixel sub = cast(c + du, r + dv);
            if (sub.valid()) {
              sum += sub.depth;
              ++hits;
            }
          }
        depth = (hits > 0 && hits >= config_.min_return_fraction * n * n)
                    ? sum / hits
                    : std::numeric_limits<double>::quiet_NaN();
      }
      if (!std::isfinite(depth) || !px.valid()) continue;
      if (px.cos_incidence < cos_max) continue;
      if (drop < config_.dropout_probability) continue;
      depth += (config_.noise_base_mm + config_.noise_k_per_mm * depth * depth) * g;
      if (fb > 0.0 && config_.disparity_step_px > 0.0 && depth > 0.0) {
        const double disparity =
            std::round(fb / depth / config_.disparity_step_px) * config_.disparity_step_px;
        if (!(disparity > 0.0)) continue;
        depth = fb / disparity;
      }
      if (depth < config_.min_depth_mm || depth > config_.max_depth_mm) continue;
      const Vec3 d_cam = ray_camera(c, r);
      out.cloud.at(r, c) = T * (d_cam * (depth / d_cam.z()));
    }
  }
  return out;
}

}  // namespace depal::sim
