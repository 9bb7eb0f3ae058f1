#include "depal/sim/run_pallet.hpp"

#include "depal/sim/oracle_perception.hpp"

namespace depal::sim {

Perception Perception::oracle() {
  Perception p;
  p.layer = [](SimCell& c) { return oracle_layer_detector(c.scene, c.line_scanner); };
  p.sweep = [](SimCell& c) { return oracle_sweep_detector(c.scene); };
  return p;
}

SimRun make_sim_run(PalletMode mode, const cell::CellConfig& config, const Scene& scene,
                    const CellTruth& truth, const Perception& perception, std::uint64_t seed) {
  SimRun run;
  run.cell = std::make_unique<SimCell>(config, scene, truth, seed);
  SimCell& c = *run.cell;
  if (mode == PalletMode::layer2d) {
    auto flow = std::make_unique<cell::Layer2dFlow>(c.config, cell::Layer2dFlowConfig{}, c.robot,
                                                    c.gripper, c.line_scanner, perception.layer(c));
    run.log = &flow->log();
    run.flow = std::move(flow);
  } else {
    auto flow =
        std::make_unique<cell::Sweep3dFlow>(c.config, cell::Sweep3dFlowConfig{}, c.robot, c.gripper,
                                            c.sweep_scanner, perception.sweep(c));
    run.log = &flow->log();
    run.flow = std::move(flow);
  }
  return run;
}

UnloadResult run_pallet(PalletMode mode, const cell::CellConfig& config, const Scene& scene,
                        const CellTruth& truth, const Perception& perception, std::uint64_t seed,
                        SimRun* finished) {
  SimRun run = make_sim_run(mode, config, scene, truth, perception, seed);
  SimCell& c = *run.cell;
  UnloadResult r = unload(*run.flow, *run.log, c.config, c.robot, c.gripper, c.scene);
  if (finished) *finished = std::move(run);
  return r;
}

SimCellService::SimCellService(SimRun run) : run_(std::move(run)) {}

cell::NextPick SimCellService::next_pick() {
  cell::NextPick n = run_.flow->next_pick();
  if (const auto* g = std::get_if<cell::Grasp>(&n)) outstanding_ = *g;
  return n;
}

void SimCellService::report_result(std::uint64_t id, bool ok, std::optional<double> vacuum_kpa) {
  if (ok && outstanding_ && outstanding_->id == id) {
    SimCell& c = *run_.cell;
    // The real robot lifted the box: do the same to the simulated scene.
    if (c.robot.move_linear(outstanding_->T_base_tool).ok) {
      c.gripper.grip();
      c.gripper.release();
    }
  }
  outstanding_.reset();
  run_.flow->report_result(id, ok, vacuum_kpa);
}

}  // namespace depal::sim
