// depal simulate-pallet: a random pallet for `depal run`.

#include <iostream>
#include <memory>

#include "command.hpp"
#include "depal/interfaces/models_json.hpp"
#include "depal/interfaces/scene_json.hpp"
#include "depal/sim/pallets.hpp"

namespace depal::cli {

namespace {

struct SimulatePalletOptions {
  std::string mode, out;
  std::string models;  ///< sweep3d: MODELS.json with the pile's box types
  std::uint64_t seed = 1;
};

const bool registered = register_command(
    "simulate-pallet", "Write a random pallet (layered for layer2d, jumbled for sweep3d)",
    [](CLI::App& app) -> std::function<int()> {
      auto o = std::make_shared<SimulatePalletOptions>();
      app.add_option("--mode", o->mode, "layer2d or sweep3d")->required();
      app.add_option("--out", o->out, "SCENE.json to write")->required();
      app.add_option("--seed", o->seed, "random seed (default 1)");
      app.add_option("--models", o->models,
                     "sweep3d: MODELS.json with the pile's box types (default: carton and tray)");
      return [o] {
        const sim::PalletMode mode = sim::parse_pallet_mode(o->mode);
        if (!o->models.empty() && mode != sim::PalletMode::sweep3d)
          throw std::invalid_argument("--models applies to --mode sweep3d only");
        const sim::Scene scene = sim::random_pallet(
            mode, o->seed,
            o->models.empty() ? std::vector<algo::BoxModel>{} : io::read_models_json(o->models));
        io::write_scene_json(o->out, scene);
        std::cout << o->out << ": " << scene.boxes.size() << " boxes\n";
        return kExitOk;
      };
    });

}  // namespace

}  // namespace depal::cli
