#pragma once
// The perception `depal run` / `eval-cell` / `serve --scene` plug into the simulated cell:
// "real" = the 2D corner detector (issue 2) and the 3D box detector (issue 3) on the simulated
// sensor data; "oracle" = the simulator's ground truth (sim/oracle_perception.hpp).

#include <string>
#include <vector>

#include "depal/algorithms/box_model.hpp"
#include "depal/sim/run_pallet.hpp"

namespace depal::cli {

/// `name` is "real" or "oracle" (std::invalid_argument otherwise). `models` are the box models
/// the 3D detector knows (MODELS.json; empty = the 3D generator's default models).
sim::Perception make_perception(const std::string& name, const std::vector<algo::BoxModel>& models);

}  // namespace depal::cli
