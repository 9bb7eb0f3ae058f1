#include "perception.hpp"

#include <stdexcept>

#include "depal/cell/perception.hpp"
#include "depal/sim/scenes3d.hpp"

namespace depal::cli {

sim::Perception make_perception(const std::string& name,
                                const std::vector<algo::BoxModel>& models) {
  if (name == "oracle") return sim::Perception::oracle();
  if (name != "real")
    throw std::invalid_argument("--perception must be real or oracle, got '" + name + "'");
  sim::Perception p;
  const std::vector<algo::BoxModel> known =
      models.empty() ? sim::SceneGenConfig::default_models() : models;
  p.sweep = [known](sim::SimCell&) { return cell::make_sweep_detector(known); };
  p.layer = [](sim::SimCell&) -> cell::LayerDetector {
    throw std::invalid_argument(
        "--perception real --mode layer2d: the 2D corner detector (issue 2) is not in this build "
        "yet; use --perception oracle");
  };
  return p;
}

}  // namespace depal::cli
