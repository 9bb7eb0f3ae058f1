#pragma once
// Random pallets for `depal simulate-pallet`, `depal eval-cell` and the demo, and fitting the
// cell's installation parameters to a simulated pallet.

#include <cstdint>

#include "depal/cell/cell_config.hpp"
#include "depal/sim/scene.hpp"

namespace depal::sim {

enum class PalletMode { layer2d, sweep3d };

/// "layer2d" or "sweep3d"; anything else throws std::invalid_argument.
PalletMode parse_pallet_mode(const std::string& name);

/// layer2d: 2-4 tightly packed layers (1-3 mm gaps) of one box type on a 1100 x 600 mm pallet,
/// each layer turned by 0 or 90 deg, the top layer partly picked; the box size is drawn per seed
/// (L 300-450, W 180..L-80, H 120-250 mm: never the papers' 350 x 250 x 150).
/// sweep3d: a jumbled pile of the two mixed types of the 3D generator (400 x 300 x 180 and
/// 300 x 200 x 120 mm), some stacked, some tilted, on the same pallet.
Scene random_pallet(PalletMode mode, std::uint64_t seed);

/// The installer's parameters for this pallet: pallet size and H_p from the scene; for layer2d
/// also the box size (all boxes must be the same size: std::invalid_argument otherwise), L_h =
/// box height and Hh_max = the heap rounded up to whole layers (at least the configured value).
cell::CellConfig fit_cell_to_scene(cell::CellConfig config, const Scene& scene, PalletMode mode);

}  // namespace depal::sim
