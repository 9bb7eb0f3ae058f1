#pragma once
// truth.json: the ground truth of simulated 3D clouds (`depal simulate3d`), one entry per cloud.
// Frame: the cloud's frame, which for simulated clouds is the world (pallet) frame: origin at
// the centre of the pallet top, z up, x along the pallet length. Lengths mm, angles deg.
// Every key is described in docs/sim3d.md.

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "depal/sim/scenario3d.hpp"

namespace depal::io {

/// One cloud's entry: {"file", "scene", "sensor", "seed", "width", "height", "pallet",
/// "sensor_poses", ["camera"], "boxes": [...]}.
nlohmann::json scenario_truth_json(const sim::Scenario3d& scenario, const std::string& cloud_file);

/// The whole document: {"frame", "units", "clouds": entries}.
std::string format_truth_json(const std::vector<nlohmann::json>& entries);

}  // namespace depal::io
