#include "depal/sim/pallets.hpp"

#include <cmath>
#include <random>
#include <stdexcept>

#include "depal/sim/layer_scene.hpp"
#include "depal/sim/scenes3d.hpp"

namespace depal::sim {

PalletMode parse_pallet_mode(const std::string& name) {
  if (name == "layer2d") return PalletMode::layer2d;
  if (name == "sweep3d") return PalletMode::sweep3d;
  throw std::invalid_argument("unknown mode '" + name + "' (layer2d or sweep3d)");
}

Scene random_pallet(PalletMode mode, std::uint64_t seed,
                    const std::vector<algo::BoxModel>& models_3d) {
  std::mt19937_64 rng(seed * 0x9E3779B97F4A7C15ull + 17);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  SceneGenConfig gen;
  gen.pallet_size_mm = Vec2(1100.0, 600.0);
  gen.pallet_base_height_mm = 1000.0;
  if (mode == PalletMode::sweep3d) {
    gen.jumbled_box_count = 6 + static_cast<int>(u(rng) * 7.0);
    if (!models_3d.empty()) gen.models = models_3d;
    return generate_scene(SceneKind::jumbled, gen, seed);
  }
  // The 2D layer generator (layer_scene.hpp) with general box sizes and layer patterns.
  LayeredPalletConfig pc;
  pc.pallet.size_mm = gen.pallet_size_mm;
  pc.pallet.base_height_mm = gen.pallet_base_height_mm;
  do {
    const double L = std::round(260.0 + 200.0 * u(rng));
    const double W = std::round(170.0 + (L - 80.0 - 170.0) * u(rng));
    pc.box_size_mm = Vec3(L, W, std::round(110.0 + 150.0 * u(rng)));
  } while (is_paper_box_size(pc.box_size_mm));
  pc.layers = 2 + static_cast<int>(u(rng) * 3.0);
  const double pattern = u(rng);
  pc.pattern = pattern < 0.15 ? LayerPattern::kScattered : LayerPattern::kGrid;
  if (pattern >= 0.15 && pattern < 0.6) {
    // Layers square to the pallet, crossed or not (a palletiser's patterns).
    for (int k = 0; k < pc.layers; ++k) pc.layer_yaws_deg.push_back(u(rng) < 0.5 ? 0.0 : 90.0);
  }  // else: every grid layer at its own arbitrary yaw (paper 001)
  pc.gap_min_mm = 1.0 + 2.0 * u(rng);
  pc.gap_max_mm = pc.gap_min_mm + 6.0 * u(rng);
  pc.yaw_jitter_deg = 0.8 * u(rng);
  pc.position_jitter_mm = 1.5 * u(rng);
  pc.top_removed_fraction = 0.5 * u(rng);
  pc.scattered_boxes = 4 + static_cast<int>(u(rng) * 4.0);
  pc.require_support = true;
  pc.anchor_grid = true;
  return make_layered_pallet(pc, rng());
}

cell::CellConfig fit_cell_to_scene(cell::CellConfig c, const Scene& scene, PalletMode mode) {
  c.pallet_size_mm = scene.pallet.size_mm;
  c.base_height_mm = scene.pallet.base_height_mm;
  if (mode == PalletMode::layer2d && !scene.boxes.empty()) {
    const Vec3 s0 = scene.boxes.front().box.size_mm;
    double top = 0.0;
    for (const SceneBox& b : scene.boxes) {
      if ((b.box.size_mm - s0).norm() > 1e-6)
        throw std::invalid_argument(
            "layer2d needs identical boxes (the paper's layered pallet); this scene mixes sizes");
      for (const Vec3& p : b.box.corners_world()) top = std::max(top, p.z());
    }
    c.box_size_mm = Vec3(std::max(s0.x(), s0.y()), std::min(s0.x(), s0.y()), s0.z());
    c.layer_height_mm = s0.z();
    // Whole layers, so that every scan plane lies mid-layer (eq. 1 assumes it).
    c.max_heap_height_mm = std::ceil(std::max(c.max_heap_height_mm, top) / s0.z() - 1e-6) * s0.z();
  }
  c.validate();
  return c;
}

}  // namespace depal::sim
