#pragma once
// Random pallets for `depal simulate-pallet`, `depal eval-cell` and the demo, and fitting the
// cell's installation parameters to a simulated pallet.

#include <cstdint>
#include <vector>

#include "depal/algorithms/box_model.hpp"
#include "depal/cell/cell_config.hpp"
#include "depal/sim/scene.hpp"

namespace depal::sim {

enum class PalletMode { layer2d, sweep3d };

/// "layer2d" or "sweep3d"; anything else throws std::invalid_argument.
PalletMode parse_pallet_mode(const std::string& name);

/// layer2d: 2-4 layers of one box type on a 1100 x 600 mm pallet from the 2D layer generator
/// (make_layered_pallet): 15 % scattered layers (every box at its own yaw), 45 % grid layers
/// square to the pallet (0 or 90 deg per layer), 40 % grid layers each at an arbitrary yaw; gaps
/// 1-9 mm, yaw jitter < 0.8 deg, every box above the first layer stands on one below, the top
/// layer partly picked. Box size drawn per seed: L 260-460, W 170..L-80, H 110-260 mm, never a
/// size of the papers (is_paper_box_size).
/// sweep3d: a jumbled pile of `models_3d` (empty: the two mixed types of the 3D generator,
/// 400 x 300 x 180 and 300 x 200 x 120 mm), some stacked, some tilted, on the same pallet;
/// layer2d ignores `models_3d`.
Scene random_pallet(PalletMode mode, std::uint64_t seed,
                    const std::vector<algo::BoxModel>& models_3d = {});

/// The installer's parameters for this pallet: pallet size and H_p from the scene; for layer2d
/// also the box size (all boxes must be the same size: std::invalid_argument otherwise), L_h =
/// box height and Hh_max = the heap rounded up to whole layers (at least the configured value).
cell::CellConfig fit_cell_to_scene(cell::CellConfig config, const Scene& scene, PalletMode mode);

}  // namespace depal::sim
