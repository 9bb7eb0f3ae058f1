// depal run: unload a simulated pallet with the layer2d or sweep3d flow.

#include <filesystem>
#include <iostream>
#include <memory>

#include "command.hpp"
#include "depal/interfaces/cell_json.hpp"
#include "depal/interfaces/models_json.hpp"
#include "depal/interfaces/run_report.hpp"
#include "depal/interfaces/scene_json.hpp"
#include "perception.hpp"

namespace depal::cli {

namespace {

struct RunOptions {
  std::string scene, mode, cell, models, report, perception = "real";
  std::uint64_t seed = 1;
  bool json = false;
};

int run_run(const RunOptions& o) {
  const sim::PalletMode mode = sim::parse_pallet_mode(o.mode);
  const sim::Scene scene = io::read_scene_json(o.scene);
  // Without CELL.json the installer's pallet parameters are taken from the scene.
  const cell::CellConfig config =
      o.cell.empty() ? sim::fit_cell_to_scene(cell::CellConfig::paper_setup(), scene, mode)
                     : io::read_cell_json(o.cell);
  const std::vector<algo::BoxModel> models =
      o.models.empty() ? std::vector<algo::BoxModel>{} : io::read_models_json(o.models);
  const sim::Perception perception = make_perception(o.perception, models);
  sim::SimRun finished;
  const sim::UnloadResult r = sim::run_pallet(mode, config, scene, sim::CellTruth::from(config),
                                              perception, o.seed, &finished);
  std::string report_path;
  if (!o.report.empty()) {
    io::ReportInput in;
    in.title = o.mode + " unloading of " + std::filesystem::path(o.scene).filename().string() +
               " (" + o.perception + " perception)";
    in.scene = &finished.cell->scene;
    in.result = &r;
    in.log = finished.log;
    in.T_base_pallet = config.T_base_pallet;
    report_path = io::write_run_report(o.report, in);
  }
  if (o.json) {
    std::cout << io::run_result_json(r).dump(2) << "\n";
  } else {
    std::cout << o.mode << ": " << r.picked << " picked, " << r.failed << " failed, "
              << r.interventions << " interventions, " << r.left.size() << " left; " << r.time_s
              << " s, " << r.picks_per_hour << " picks per hour\n";
    for (const std::string& why : r.intervention_reasons)
      std::cout << "  intervention: " << why << "\n";
    if (!report_path.empty()) std::cout << "report: " << report_path << "\n";
  }
  return kExitOk;
}

const bool registered = register_command(
    "run", "Unload a simulated pallet (SCENE.json) with the layer2d or sweep3d flow",
    [](CLI::App& app) -> std::function<int()> {
      auto o = std::make_shared<RunOptions>();
      app.add_option("--scene", o->scene, "SCENE.json (pallet frame)")->required();
      app.add_option("--mode", o->mode, "layer2d (paper 001) or sweep3d (paper 000)")->required();
      app.add_option("--cell", o->cell,
                     "CELL.json (default: the papers' set-up fitted to the scene)");
      app.add_option("--models", o->models, "MODELS.json: box models for the 3D detector");
      app.add_option("--seed", o->seed, "sensor noise seed (default 1)");
      app.add_option("--perception", o->perception,
                     "real (the detectors) or oracle (simulator ground truth)");
      app.add_flag("--json", o->json, "print the result as JSON");
      app.add_option("--report", o->report, "write DIR/report.html");
      return [o] { return run_run(*o); };
    });

}  // namespace

}  // namespace depal::cli
