#include "depal/sim/scenes3d.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <random>
#include <stdexcept>
#include <string>

#include "depal/geometry/box_overlap.hpp"
#include "depal/geometry/pose.hpp"

namespace depal::sim {

namespace {

using Rng = std::mt19937_64;

double uniform(Rng& rng, double lo, double hi) {
  return std::uniform_real_distribution<double>(lo, hi)(rng);
}
bool chance(Rng& rng, double p) {
  return uniform(rng, 0.0, 1.0) < p;
}
int pick(Rng& rng, int n) {
  return std::uniform_int_distribution<int>(0, n - 1)(rng);
}

OrientedBox make_box(const Vec3& size, const Mat3& R, const Vec3& centre) {
  OrientedBox b;
  b.size_mm = size;
  b.T_world_box.linear() = R;
  b.T_world_box.translation() = centre;
  return b;
}

/// Axis-aligned xy bounds of a box's vertical projection.
struct Rect {
  Vec2 lo = Vec2::Constant(std::numeric_limits<double>::infinity());
  Vec2 hi = Vec2::Constant(-std::numeric_limits<double>::infinity());
};

Rect footprint(const OrientedBox& b) {
  Rect r;
  for (const Vec3& c : b.corners_world()) {
    r.lo = r.lo.cwiseMin(c.head<2>());
    r.hi = r.hi.cwiseMax(c.head<2>());
  }
  return r;
}

double bottom_z(const OrientedBox& b) {
  double z = std::numeric_limits<double>::infinity();
  for (const Vec3& c : b.corners_world()) z = std::min(z, c.z());
  return z;
}

double top_z(const OrientedBox& b) {
  double z = -std::numeric_limits<double>::infinity();
  for (const Vec3& c : b.corners_world()) z = std::max(z, c.z());
  return z;
}

/// Lowers the box from above the pile until it touches something (5 mm steps, then bisection
/// to 1e-9 mm); it ends up touching but not interpenetrating. Only the pallet and the boxes
/// whose xy bounds overlap the box's can be met on the way down.
void drop(OrientedBox& b, const Scene& scene, const OrientedBox& pallet) {
  const Rect f = footprint(b);
  std::vector<const OrientedBox*> below{&pallet};
  double highest = 0.0;
  for (const SceneBox& o : scene.boxes) {
    const Rect g = footprint(o.box);
    if (!o.present || (g.lo.array() > f.hi.array()).any() || (f.lo.array() > g.hi.array()).any())
      continue;
    below.push_back(&o.box);
    highest = std::max(highest, top_z(o.box));
  }
  const auto collides = [&] {
    return std::any_of(below.begin(), below.end(),
                       [&](const OrientedBox* o) { return boxes_overlap(b, *o); });
  };
  double& z = b.T_world_box.translation().z();
  double z_clear = highest + (b.centre().z() - bottom_z(b)) + 1.0;
  double z_hit = z_clear;
  for (;;) {
    z = z_clear - 5.0;
    if (collides()) {
      z_hit = z;
      break;
    }
    z_clear = z;
  }
  for (int i = 0; i < 32; ++i) {
    z = 0.5 * (z_clear + z_hit);
    (collides() ? z_hit : z_clear) = z;
  }
  z = z_clear;
}

/// The vertical axis (0..2) of an untilted box, -1 when tilted.
int vertical_axis(const OrientedBox& b) {
  for (int k = 0; k < 3; ++k)
    if (std::abs(b.T_world_box.linear()(2, k)) > std::cos(1e-6)) return k;
  return -1;
}

/// True when p's vertical projection falls inside the top face of the untilted box.
bool above_top_face(const Vec3& p_world, const OrientedBox& support) {
  const int k = vertical_axis(support);
  if (k < 0) return false;
  const Vec3 p = support.T_world_box.inverse() * p_world;
  const Vec3 h = support.half();
  for (int a = 0; a < 3; ++a)
    if (a != k && std::abs(p[a]) > h[a]) return false;
  return true;
}

bool inside_pallet(const Rect& r, const Vec2& pallet_size) {
  const Vec2 h = 0.5 * pallet_size;
  return (r.lo.array() >= -h.array() - 1e-9).all() && (r.hi.array() <= h.array() + 1e-9).all();
}

Scene empty_scene(const SceneGenConfig& c) {
  Scene s;
  s.pallet.size_mm = c.pallet_size_mm;
  s.pallet.base_height_mm = c.pallet_base_height_mm;
  return s;
}

Scene make_jumbled(const SceneGenConfig& c, Rng& rng) {
  Scene s = empty_scene(c);
  const OrientedBox pallet = s.pallet_body();
  for (int n = 0; n < c.jumbled_box_count; ++n) {
    for (int attempt = 0; attempt < c.attempts_per_box; ++attempt) {
      const algo::BoxModel& m =
          c.models[static_cast<size_t>(pick(rng, static_cast<int>(c.models.size())))];
      Mat3 R = Mat3::Identity();
      if (chance(rng, c.on_side_probability))
        R = Eigen::AngleAxisd(kPi / 2, Vec3::UnitX()).toRotationMatrix();
      R = rot_z(uniform(rng, 0.0, kPi)) * R;
      if (chance(rng, c.tilt_probability)) {
        const double phi = uniform(rng, 0.0, 2.0 * kPi);
        const double tilt = deg2rad(uniform(rng, c.min_tilt_deg, c.max_tilt_deg));
        R = Eigen::AngleAxisd(tilt, Vec3(std::cos(phi), std::sin(phi), 0.0)).toRotationMatrix() * R;
      }
      OrientedBox b = make_box(m.size_mm, R, Vec3::Zero());
      std::vector<const OrientedBox*> flat;
      for (const SceneBox& o : s.boxes)
        if (vertical_axis(o.box) >= 0) flat.push_back(&o.box);
      Vec2 xy;
      if (!flat.empty() && chance(rng, c.stack_probability)) {
        const OrientedBox& target =
            *flat[static_cast<size_t>(pick(rng, static_cast<int>(flat.size())))];
        const Rect f = footprint(target);
        xy = target.centre().head<2>() + Vec2(uniform(rng, -0.3, 0.3) * (f.hi.x() - f.lo.x()),
                                              uniform(rng, -0.3, 0.3) * (f.hi.y() - f.lo.y()));
      } else {
        const Rect f = footprint(b);
        const Vec2 h = 0.5 * c.pallet_size_mm;
        if (f.hi.x() - f.lo.x() > 2 * h.x() || f.hi.y() - f.lo.y() > 2 * h.y()) continue;
        xy = Vec2(uniform(rng, -h.x() - f.lo.x(), h.x() - f.hi.x()),
                  uniform(rng, -h.y() - f.lo.y(), h.y() - f.hi.y()));
      }
      b.T_world_box.translation().head<2>() = xy;
      if (!inside_pallet(footprint(b), c.pallet_size_mm)) continue;
      drop(b, s, pallet);
      if (top_z(b) > c.max_pile_height_mm) continue;
      // Plausible rest: every support is untilted and the centre of mass is above one of them.
      s.boxes.push_back(SceneBox{b, m.name, true});
      const std::vector<int> sup = supporters_of(s, static_cast<int>(s.boxes.size()) - 1);
      const bool flat_supports = std::all_of(sup.begin(), sup.end(), [&](int j) {
        return j == kPalletHit || vertical_axis(s.boxes[static_cast<size_t>(j)].box) >= 0;
      });
      const bool com_supported = std::any_of(sup.begin(), sup.end(), [&](int j) {
        return above_top_face(b.centre(),
                              j == kPalletHit ? pallet : s.boxes[static_cast<size_t>(j)].box);
      });
      if (!sup.empty() && flat_supports && com_supported) break;
      s.boxes.pop_back();
    }
  }
  return s;
}

/// The n - 1 gaps between n neighbouring boxes, each uniform in [lo, hi].
std::vector<double> random_gaps(Rng& rng, int n, double lo, double hi) {
  std::vector<double> g(static_cast<size_t>(std::max(0, n - 1)));
  for (double& v : g) v = uniform(rng, lo, hi);
  return g;
}

Scene make_layered(const SceneGenConfig& c, Rng& rng, double gap_lo, double gap_hi,
                   double yaw_jitter_deg) {
  Scene s = empty_scene(c);
  Rect extent;  // where the next layer may stand: the pallet, then the layer below
  extent.lo = -0.5 * c.pallet_size_mm;
  extent.hi = 0.5 * c.pallet_size_mm;
  double z0 = 0.0;
  const int first_model = pick(rng, static_cast<int>(c.models.size()));
  for (int layer = 0; layer < c.layers; ++layer) {
    // Consecutive layers cycle through the models, so a scene always mixes box types.
    const algo::BoxModel& m = c.models[static_cast<size_t>(first_model + layer) % c.models.size()];
    const bool turned = chance(rng, 0.5);
    const Vec2 fp = turned ? Vec2(m.size_mm.y(), m.size_mm.x()) : m.size_mm.head<2>();
    const Mat3 R = rot_z(turned ? kPi / 2 : 0.0);
    const Vec2 avail = extent.hi - extent.lo;
    const int nx = static_cast<int>(std::floor((avail.x() + gap_hi) / (fp.x() + gap_hi)));
    const int ny = static_cast<int>(std::floor((avail.y() + gap_hi) / (fp.y() + gap_hi)));
    if (nx < 1 || ny < 1) break;
    const Vec2 mid = 0.5 * (extent.lo + extent.hi);
    const std::vector<double> gy = random_gaps(rng, ny, gap_lo, gap_hi);
    double y = mid.y() - 0.5 * (ny * fp.y() + std::accumulate(gy.begin(), gy.end(), 0.0));
    std::vector<SceneBox> row_boxes;
    for (int j = 0; j < ny; ++j) {
      const std::vector<double> gx = random_gaps(rng, nx, gap_lo, gap_hi);
      double x = mid.x() - 0.5 * (nx * fp.x() + std::accumulate(gx.begin(), gx.end(), 0.0));
      for (int i = 0; i < nx; ++i) {
        const Vec3 centre(x + 0.5 * fp.x(), y + 0.5 * fp.y(), z0 + 0.5 * m.size_mm.z());
        row_boxes.push_back(SceneBox{make_box(m.size_mm, R, centre), m.name, true});
        if (i + 1 < nx) x += fp.x() + gx[static_cast<size_t>(i)];
      }
      if (j + 1 < ny) y += fp.y() + gy[static_cast<size_t>(j)];
    }
    Rect next;
    for (const SceneBox& b : row_boxes) {
      const Rect f = footprint(b.box);
      next.lo = next.lo.cwiseMin(f.lo);
      next.hi = next.hi.cwiseMax(f.hi);
    }
    if (layer + 1 == c.layers) {  // the top layer: some boxes already picked
      std::shuffle(row_boxes.begin(), row_boxes.end(), rng);
      const auto removed = static_cast<size_t>(std::floor(
          uniform(rng, 0.0, c.top_layer_removed_max) * static_cast<double>(row_boxes.size())));
      row_boxes.resize(row_boxes.size() - removed);
    }
    const size_t first_in_layer = s.boxes.size();
    s.boxes.insert(s.boxes.end(), row_boxes.begin(), row_boxes.end());
    if (yaw_jitter_deg > 0.0) {
      for (size_t i = first_in_layer; i < s.boxes.size(); ++i) {
        const Iso3 nominal = s.boxes[i].box.T_world_box;
        s.boxes[i].box.T_world_box.linear() =
            rot_z(deg2rad(uniform(rng, -yaw_jitter_deg, yaw_jitter_deg))) * R;
        for (size_t j = first_in_layer; j < s.boxes.size(); ++j)
          if (j != i && boxes_overlap(s.boxes[i].box, s.boxes[j].box)) {
            s.boxes[i].box.T_world_box = nominal;
            break;
          }
      }
    }
    extent = next;
    z0 += m.size_mm.z();
  }
  return s;
}

}  // namespace

std::string_view to_string(SceneKind kind) {
  switch (kind) {
    case SceneKind::jumbled:
      return "jumbled";
    case SceneKind::neat:
      return "neat";
    case SceneKind::tight:
      return "tight";
  }
  return "?";
}

SceneKind parse_scene_kind(std::string_view name) {
  for (SceneKind k : {SceneKind::jumbled, SceneKind::neat, SceneKind::tight})
    if (name == to_string(k)) return k;
  throw std::invalid_argument("unknown scene kind '" + std::string(name) +
                              "' (jumbled, neat or tight)");
}

std::vector<algo::BoxModel> SceneGenConfig::default_models() {
  return {algo::BoxModel{"carton", Vec3(400.0, 300.0, 180.0)},
          algo::BoxModel{"tray", Vec3(300.0, 200.0, 120.0)}};
}

void SceneGenConfig::validate() const {
  auto fail = [](const std::string& what) {
    throw std::invalid_argument("SceneGenConfig: " + what);
  };
  if (models.empty()) fail("models must not be empty");
  for (const auto& m : models)
    if (!(m.size_mm.array() > 0.0).all() || !m.size_mm.allFinite())
      fail("model '" + m.name + "' needs a positive size");
  if (!(pallet_size_mm.array() > 0.0).all() || !pallet_size_mm.allFinite())
    fail("pallet_size_mm must be > 0");
  if (!(pallet_base_height_mm > 0.0)) fail("pallet_base_height_mm must be > 0");
  if (jumbled_box_count < 0 || attempts_per_box < 1)
    fail("jumbled_box_count >= 0 and attempts_per_box >= 1");
  for (double p : {stack_probability, tilt_probability, on_side_probability, top_layer_removed_max})
    if (!(p >= 0.0 && p <= 1.0)) fail("probabilities and top_layer_removed_max must be in [0, 1]");
  if (!(min_tilt_deg >= 0.0 && max_tilt_deg >= min_tilt_deg && max_tilt_deg < 45.0))
    fail("need 0 <= min_tilt <= max_tilt < 45 deg");
  if (!(max_pile_height_mm > 0.0)) fail("max_pile_height_mm must be > 0");
  if (layers < 1) fail("layers must be >= 1");
  if (!(neat_gap_min_mm >= 0.0 && neat_gap_max_mm >= neat_gap_min_mm))
    fail("need 0 <= neat_gap_min <= neat_gap_max");
  if (!(tight_gap_min_mm >= 0.0 && tight_gap_max_mm >= tight_gap_min_mm))
    fail("need 0 <= tight_gap_min <= tight_gap_max");
  if (!(neat_yaw_jitter_deg >= 0.0 && neat_yaw_jitter_deg < 45.0))
    fail("neat_yaw_jitter_deg in [0, 45)");
}

Scene generate_scene(SceneKind kind, const SceneGenConfig& config, std::uint64_t seed) {
  config.validate();
  Rng rng(seed);
  switch (kind) {
    case SceneKind::jumbled:
      return make_jumbled(config, rng);
    case SceneKind::neat:
      return make_layered(config, rng, config.neat_gap_min_mm, config.neat_gap_max_mm,
                          config.neat_yaw_jitter_deg);
    case SceneKind::tight:
      return make_layered(config, rng, config.tight_gap_min_mm, config.tight_gap_max_mm, 0.0);
  }
  throw std::invalid_argument("unknown scene kind");
}

std::vector<int> supporters_of(const Scene& scene, int index, double tolerance_mm) {
  OrientedBox lowered = scene.boxes[static_cast<size_t>(index)].box;
  lowered.T_world_box.translation().z() -= tolerance_mm;
  std::vector<int> out;
  if (boxes_overlap(lowered, scene.pallet_body())) out.push_back(kPalletHit);
  for (size_t j = 0; j < scene.boxes.size(); ++j)
    if (static_cast<int>(j) != index && scene.boxes[j].present &&
        boxes_overlap(lowered, scene.boxes[j].box))
      out.push_back(static_cast<int>(j));
  return out;
}

bool is_untilted(const OrientedBox& box) {
  return vertical_axis(box) >= 0;
}

}  // namespace depal::sim
