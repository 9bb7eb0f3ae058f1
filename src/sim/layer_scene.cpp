#include "depal/sim/layer_scene.hpp"

#include <algorithm>
#include <cmath>
#include <random>
#include <stdexcept>
#include <string>

#include "depal/geometry/box_overlap.hpp"
#include "depal/geometry/pose.hpp"

namespace depal::sim {

namespace {

/// A box footprint in the pallet's top plane: centre, yaw and half extents (mm, rad).
struct Footprint {
  Vec2 centre;
  double yaw;
  Vec2 half;
  Vec2 axis_x() const { return Vec2(std::cos(yaw), std::sin(yaw)); }
  Vec2 axis_y() const { return Vec2(-std::sin(yaw), std::cos(yaw)); }
  double radius_along(const Vec2& n) const {
    return half.x() * std::abs(axis_x().dot(n)) + half.y() * std::abs(axis_y().dot(n));
  }
};

bool inside_pallet(const Footprint& f, const Pallet& p) {
  return f.radius_along(Vec2::UnitX()) + std::abs(f.centre.x()) <= 0.5 * p.size_mm.x() &&
         f.radius_along(Vec2::UnitY()) + std::abs(f.centre.y()) <= 0.5 * p.size_mm.y();
}

/// The box standing on the footprint (for the separating-axis test; only x, y matter).
OrientedBox footprint_box(const Footprint& f) {
  OrientedBox b;
  b.size_mm = Vec3(2.0 * f.half.x(), 2.0 * f.half.y(), 1.0);
  b.T_world_box.linear() = rot_z(f.yaw);
  b.T_world_box.translation() = Vec3(f.centre.x(), f.centre.y(), 0.0);
  return b;
}

/// True when the footprints are closer than margin_mm (or overlap).
bool too_close(const Footprint& a, const std::vector<Footprint>& placed, double margin_mm) {
  const OrientedBox ba = footprint_box(a);
  return std::any_of(placed.begin(), placed.end(), [&](const Footprint& o) {
    return sat_separation(ba, footprint_box(o)) < margin_mm;
  });
}

std::uint64_t splitmix64(std::uint64_t x) {
  x += 0x9E3779B97F4A7C15ull;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  return x ^ (x >> 31);
}

double uniform(std::mt19937_64& rng, double lo, double hi) {
  return std::uniform_real_distribution<double>(lo, hi)(rng);
}

std::vector<Footprint> grid_layer(const LayeredPalletConfig& c, int layer, std::mt19937_64& rng) {
  const Vec2 half(0.5 * c.box_size_mm.x(), 0.5 * c.box_size_mm.y());
  const double drawn = uniform(rng, 0.0, kPi);
  const double yaw =
      c.layer_yaws_deg.empty()
          ? drawn
          : deg2rad(c.layer_yaws_deg[static_cast<size_t>(layer) % c.layer_yaws_deg.size()]);
  const double gap = uniform(rng, c.gap_min_mm, c.gap_max_mm);
  const Vec2 pitch = 2.0 * half + Vec2::Constant(gap);
  Vec2 offset(uniform(rng, 0.0, pitch.x()), uniform(rng, 0.0, pitch.y()));
  const Mat2 R = Eigen::Rotation2Dd(yaw).toRotationMatrix();
  if (c.anchor_grid) {
    // The lattice through the box whose footprint touches the pallet's (-x, -y) corner, kept
    // clear of the edges by the position jitter.
    const Footprint f{Vec2::Zero(), yaw, half};
    const Vec2 reach_xy(f.radius_along(Vec2::UnitX()), f.radius_along(Vec2::UnitY()));
    offset = R.transpose() * (-0.5 * c.pallet.size_mm + reach_xy +
                              Vec2::Constant(3.0 * c.position_jitter_mm + 1.0));
  }
  const double reach = 0.5 * c.pallet.size_mm.norm();
  const int nx = static_cast<int>(std::ceil(reach / pitch.x())) + 1;
  const int ny = static_cast<int>(std::ceil(reach / pitch.y())) + 1;
  std::normal_distribution<double> jitter(0.0, 1.0);
  std::vector<Footprint> out;
  for (int ix = -nx; ix <= nx; ++ix) {
    for (int iy = -ny; iy <= ny; ++iy) {
      Footprint f;
      f.centre = R * (offset + Vec2(ix * pitch.x(), iy * pitch.y())) +
                 c.position_jitter_mm * Vec2(jitter(rng), jitter(rng));
      f.yaw = yaw + deg2rad(c.yaw_jitter_deg) * jitter(rng);
      f.half = half;
      if (!inside_pallet(f, c.pallet) || too_close(f, out, 1.0)) continue;
      out.push_back(f);
    }
  }
  return out;
}

std::vector<Footprint> scattered_layer(const LayeredPalletConfig& c, std::mt19937_64& rng) {
  const Vec2 half(0.5 * c.box_size_mm.x(), 0.5 * c.box_size_mm.y());
  std::vector<Footprint> out;
  const Vec2 ps = 0.5 * c.pallet.size_mm;
  for (int attempt = 0;
       attempt < 40 * c.scattered_boxes && static_cast<int>(out.size()) < c.scattered_boxes;
       ++attempt) {
    Footprint f{Vec2(uniform(rng, -ps.x(), ps.x()), uniform(rng, -ps.y(), ps.y())),
                uniform(rng, 0.0, 2.0 * kPi), half};
    if (!inside_pallet(f, c.pallet) || too_close(f, out, c.gap_min_mm)) continue;
    out.push_back(f);
  }
  return out;
}

bool centre_on(const Footprint& f, const std::vector<Footprint>& below) {
  return std::any_of(below.begin(), below.end(), [&](const Footprint& b) {
    const Vec2 d = f.centre - b.centre;
    return std::abs(d.dot(b.axis_x())) <= b.half.x() && std::abs(d.dot(b.axis_y())) <= b.half.y();
  });
}

bool side_point_visible(const Scene& scene, const Vec3& origin, const Vec3& q,
                        const Iso3& T_sensor_world, const LmsConfig& lms) {
  const Vec3 q_sensor = T_sensor_world * q;
  const double angle = rad2deg(std::atan2(q_sensor.y(), q_sensor.x()));
  const double end = lms.start_angle_deg + (lms.beam_count - 1) * lms.step_deg;
  if (angle < lms.start_angle_deg || angle > end) return false;
  const double dist = (q - origin).norm();
  if (dist < lms.min_range_mm || dist > lms.max_range_mm) return false;
  const auto hit = raycast(scene, origin, (q - origin) / dist, lms.max_range_mm);
  return hit && hit->distance_mm >= dist - 0.5;
}

}  // namespace

void LayeredPalletConfig::validate() const {
  auto fail = [](const std::string& what) {
    throw std::invalid_argument("LayeredPalletConfig: " + what);
  };
  if (!(box_size_mm.minCoeff() > 0.0)) fail("box_size_mm must be > 0");
  if (layers < 1) fail("layers must be >= 1");
  if (!(gap_min_mm >= 0.0 && gap_max_mm >= gap_min_mm)) fail("need 0 <= gap_min <= gap_max");
  if (!(top_removed_fraction >= 0.0 && top_removed_fraction < 1.0))
    fail("top_removed_fraction in [0, 1)");
  if (scattered_boxes < 1) fail("scattered_boxes must be >= 1");
  if (!(yaw_jitter_deg >= 0.0) || !(position_jitter_mm >= 0.0)) fail("jitter must be >= 0");
}

Scene make_layered_pallet(const LayeredPalletConfig& config, std::uint64_t seed,
                          int* top_layer_first) {
  config.validate();
  std::mt19937_64 rng(seed);
  Scene scene;
  scene.pallet = config.pallet;
  const double h = config.box_size_mm.z();
  std::vector<Footprint> below;
  for (int layer = 0; layer < config.layers; ++layer) {
    auto fps = config.pattern == LayerPattern::kGrid ? grid_layer(config, layer, rng)
                                                     : scattered_layer(config, rng);
    if (config.require_support && layer > 0)
      std::erase_if(fps, [&](const Footprint& f) { return !centre_on(f, below); });
    const bool top = layer + 1 == config.layers;
    if (top) {
      if (top_layer_first) *top_layer_first = static_cast<int>(scene.boxes.size());
      std::shuffle(fps.begin(), fps.end(), rng);
      const auto remove = static_cast<size_t>(config.top_removed_fraction * fps.size());
      fps.resize(std::max<size_t>(std::min<size_t>(1, fps.size()), fps.size() - remove));
    }
    below = fps;
    for (const Footprint& f : fps) {
      SceneBox b;
      b.box.size_mm = config.box_size_mm;
      b.box.T_world_box.linear() = rot_z(f.yaw);
      b.box.T_world_box.translation() = Vec3(f.centre.x(), f.centre.y(), (layer + 0.5) * h);
      b.model = "box";
      scene.boxes.push_back(b);
    }
  }
  return scene;
}

Iso3 layer_sensor_pose(const Pallet& pallet, int corner, double distance_mm, double yaw_offset_rad,
                       double height_mm) {
  static constexpr std::array<std::array<double, 2>, 4> kSigns{
      {{1, 1}, {-1, 1}, {-1, -1}, {1, -1}}};
  const auto& s = kSigns[static_cast<size_t>(((corner % 4) + 4) % 4)];
  const Vec2 c(s[0] * 0.5 * pallet.size_mm.x(), s[1] * 0.5 * pallet.size_mm.y());
  const Vec2 out = Vec2(s[0], s[1]).normalized();
  const Vec2 p = c + distance_mm * out;
  Iso3 T = Iso3::Identity();
  T.linear() = rot_z(std::atan2(-out.y(), -out.x()) + yaw_offset_rad);
  T.translation() = Vec3(p.x(), p.y(), height_mm);
  return T;
}

std::vector<TruthCorner> visible_corners(const Scene& scene, int first_box, int end_box,
                                         const Iso3& T_world_sensor, const LmsConfig& lms,
                                         const PolarScan* returns) {
  if (returns && returns->beams.size() != static_cast<size_t>(lms.beam_count))
    throw std::invalid_argument("visible_corners: the scan's beam count differs from lms");
  std::vector<TruthCorner> out;
  const Iso3 T_sensor_world = T_world_sensor.inverse();
  const Vec3 origin = T_world_sensor.translation();
  const double z = origin.z();
  // Observing beams (box index and central-ray end point): a return, and every footprint
  // sub-ray that hits something hits the same box, so the range measures that box alone.
  std::vector<std::pair<int, Vec3>> beam_hits;
  const int k = lms.footprint_samples;
  for (int i = 0; i < lms.beam_count; ++i) {
    if (returns && !returns->beams[static_cast<size_t>(i)].valid()) continue;
    const double a = deg2rad(lms.start_angle_deg + i * lms.step_deg);
    const auto ray = [&](double off) -> Vec3 {
      return T_world_sensor.linear() * Vec3(std::cos(a + off), std::sin(a + off), 0.0);
    };
    const Vec3 dir = ray(0.0);
    const auto hit = raycast(scene, origin, dir, lms.max_range_mm);
    if (!hit || hit->distance_mm < lms.min_range_mm) continue;
    int hits = 0;
    bool clean = true;
    for (int sub = 0; sub < k && clean; ++sub) {
      const auto h = raycast(scene, origin, ray(lms.footprint_offset_rad(sub)), lms.max_range_mm);
      if (!h) continue;
      ++hits;
      clean = h->what == hit->what;
    }
    if (clean && hits >= lms.min_return_fraction * k)
      beam_hits.emplace_back(hit->what, origin + hit->distance_mm * dir);
  }
  for (int bi = first_box; bi < end_box; ++bi) {
    const SceneBox& sb = scene.boxes[static_cast<size_t>(bi)];
    if (!sb.present) continue;
    const OrientedBox& box = sb.box;
    const Vec3 c = box.centre(), h = box.half();
    if (std::abs(z - c.z()) >= h.z()) continue;  // the scan plane misses this box
    const Vec3 ex = box.T_world_box.linear().col(0), ey = box.T_world_box.linear().col(1);
    for (int corner = 0; corner < 4; ++corner) {
      const double sx = (corner & 1) ? 1.0 : -1.0, sy = (corner & 2) ? 1.0 : -1.0;
      Vec3 q = c + sx * h.x() * ex + sy * h.y() * ey;
      q.z() = z;
      const Vec3 to_sensor = origin - q;
      // Convex and seen: both faces meeting at the edge face the sensor.
      if (to_sensor.dot(sx * ex) <= 0.0 || to_sensor.dot(sy * ey) <= 0.0) continue;
      if (!side_point_visible(scene, origin, q, T_sensor_world, lms)) continue;
      TruthCorner tc;
      tc.box = bi;
      tc.position_sensor = (T_sensor_world * q).head<2>();
      const std::array<Vec3, 2> dirs{-sx * ex, -sy * ey};
      const std::array<double, 2> lengths{2.0 * h.x(), 2.0 * h.y()};
      for (size_t s = 0; s < 2; ++s) {
        const Vec3& dir = dirs[s];
        const Vec3 d_sensor = T_sensor_world.linear() * dir;
        tc.side_rad[s] = std::atan2(d_sensor.y(), d_sensor.x());
        double visible = 0.0;
        // 1 mm steps, stopping at the first occluded or out-of-view point.
        for (double t = 1.0; t <= lengths[s]; t += 1.0) {
          if (!side_point_visible(scene, origin, q + t * dir, T_sensor_world, lms)) break;
          visible = t;
        }
        tc.visible_mm[s] = visible;
        for (const auto& [what, p] : beam_hits) {
          const Vec3 v = p - q;
          const double along = v.dot(dir);
          if (what != bi || along < 0.0 || along > visible || (v - along * dir).norm() >= 0.5)
            continue;
          ++tc.beams[s];
          tc.seen_mm[s] = std::max(tc.seen_mm[s], along);
        }
      }
      out.push_back(tc);
    }
  }
  return out;
}

bool is_paper_box_size(const Vec3& size_mm) {
  static const std::array<Vec3, 3> kPaper{Vec3(350, 250, 150), Vec3(350, 230, 150),
                                          Vec3(273, 215, 70)};
  Vec3 s = size_mm;
  std::sort(s.data(), s.data() + 3);
  for (Vec3 p : kPaper) {
    std::sort(p.data(), p.data() + 3);
    if ((s - p).cwiseAbs().maxCoeff() <= 5.0) return true;
  }
  return false;
}

LayerScanSample simulate_layer_scan(const LayerScanSetConfig& config, int index) {
  LayerScanSample s;
  s.seed = splitmix64(config.seed ^ splitmix64(static_cast<std::uint64_t>(index)));
  std::mt19937_64 rng(s.seed);
  LayeredPalletConfig& pc = s.pallet;
  do {
    const double l = uniform(rng, config.length_range_mm.x(), config.length_range_mm.y());
    pc.box_size_mm = Vec3(l, l * uniform(rng, 0.45, 0.95), uniform(rng, 80.0, 260.0));
  } while (is_paper_box_size(pc.box_size_mm));
  pc.layers = std::uniform_int_distribution<int>(1, 4)(rng);
  pc.pattern = uniform(rng, 0.0, 1.0) < config.scattered_fraction ? LayerPattern::kScattered
                                                                  : LayerPattern::kGrid;
  pc.gap_min_mm = uniform(rng, 1.0, 5.0);
  pc.gap_max_mm = pc.gap_min_mm + uniform(rng, 0.0, 25.0);
  pc.top_removed_fraction = uniform(rng, 0.0, 0.6);
  pc.yaw_jitter_deg = uniform(rng, 0.0, config.yaw_jitter_max_deg);
  s.scene = make_layered_pallet(pc, rng(), &s.top_layer_first);
  s.top_layer_end = static_cast<int>(s.scene.boxes.size());

  s.sensor_corner = std::uniform_int_distribution<int>(0, 3)(rng);
  s.sensor_distance_mm = uniform(rng, config.distance_range_mm.x(), config.distance_range_mm.y());
  const double yaw = deg2rad(uniform(rng, -config.yaw_offset_max_deg, config.yaw_offset_max_deg));
  const double height = (pc.layers - 0.5) * pc.box_size_mm.z();
  s.T_world_sensor =
      layer_sensor_pose(pc.pallet, s.sensor_corner, s.sensor_distance_mm, yaw, height);

  s.background_wall = uniform(rng, 0.0, 1.0) < config.wall_fraction;
  if (s.background_wall) {
    // A wall square to the sensor's axis, beyond the far end of the pallet.
    const Vec3 axis = s.T_world_sensor.linear().col(0);
    const double far =
        s.sensor_distance_mm + pc.pallet.size_mm.norm() + uniform(rng, 200.0, 1500.0);
    SceneBox wall;
    wall.model = "wall";
    wall.box.size_mm = Vec3(100.0, 8000.0, 4000.0);
    wall.box.T_world_box.linear() = s.T_world_sensor.linear();
    wall.box.T_world_box.translation() =
        s.T_world_sensor.translation() + (far + 50.0) * axis - Vec3(0, 0, height);
    s.scene.boxes.push_back(wall);
  }

  LmsConfig lms = config.lms;
  lms.seed = s.seed;
  LmsScanner scanner(lms);
  s.scan = scanner.scan(s.scene, s.T_world_sensor);
  s.corners =
      visible_corners(s.scene, s.top_layer_first, s.top_layer_end, s.T_world_sensor, lms, &s.scan);
  return s;
}

std::vector<LayerScanSample> simulate_layer_scans(const LayerScanSetConfig& config) {
  std::vector<LayerScanSample> out;
  out.reserve(static_cast<size_t>(std::max(0, config.count)));
  for (int i = 0; i < config.count; ++i) out.push_back(simulate_layer_scan(config, i));
  return out;
}

}  // namespace depal::sim
