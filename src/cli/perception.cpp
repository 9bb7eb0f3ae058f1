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
  p.sweep = [known](sim::SimCell& c) {
    return cell::make_sweep_detector(
        known,
        [&c](const algo::Detect3dResult& r, const cell::SweepView& v,
             const std::shared_ptr<const algo::ModelDatabase>& db) { c.record_sweep(r, v, db); });
  };
  p.layer = [](sim::SimCell&) { return cell::make_layer_detector(); };
  return p;
}

}  // namespace depal::cli
