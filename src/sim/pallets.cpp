#include "depal/sim/pallets.hpp"

#include <cmath>
#include <random>
#include <stdexcept>

#include "depal/sim/scenes3d.hpp"

namespace depal::sim {

PalletMode parse_pallet_mode(const std::string& name) {
  if (name == "layer2d") return PalletMode::layer2d;
  if (name == "sweep3d") return PalletMode::sweep3d;
  throw std::invalid_argument("unknown mode '" + name + "' (layer2d or sweep3d)");
}

Scene random_pallet(PalletMode mode, std::uint64_t seed) {
  std::mt19937_64 rng(seed * 0x9E3779B97F4A7C15ull + 17);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  SceneGenConfig gen;
  gen.pallet_size_mm = Vec2(1100.0, 600.0);
  gen.pallet_base_height_mm = 1000.0;
  if (mode == PalletMode::sweep3d) {
    gen.jumbled_box_count = 6 + static_cast<int>(u(rng) * 7.0);
    return generate_scene(SceneKind::jumbled, gen, seed);
  }
  const double L = std::round(300.0 + 150.0 * u(rng));
  const double W = std::round(180.0 + (L - 80.0 - 180.0) * u(rng));
  const double H = std::round(120.0 + 130.0 * u(rng));
  gen.models = {{"box", Vec3(L, W, H)}};
  gen.layers = 2 + static_cast<int>(u(rng) * 3.0);
  return generate_scene(SceneKind::tight, gen, seed);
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
