#pragma once
// One simulated unloading from a scene: builds the SimCell, the flow of the mode and its
// perception, runs it to the end. Shared by `depal run`, `depal eval-cell`, the demo and
// `depal serve --scene` (which drives the flow itself through SimCellService).

#include <functional>
#include <memory>

#include "depal/cell/layer_flow.hpp"
#include "depal/cell/sweep_flow.hpp"
#include "depal/sim/pallets.hpp"
#include "depal/sim/sim_cell.hpp"
#include "depal/sim/unload.hpp"

namespace depal::sim {

/// How each mode perceives: given the cell, the detector its flow uses.
struct Perception {
  std::function<cell::LayerDetector(SimCell&)> layer;
  std::function<cell::SweepDetector(SimCell&)> sweep;
  /// Ground truth for both (oracle_perception.hpp).
  static Perception oracle();
};

/// A SimCell with its flow, ready to be driven (by unload() or a robot server).
struct SimRun {
  std::unique_ptr<SimCell> cell;
  std::unique_ptr<cell::PickService> flow;
  const cell::FlowLog* log = nullptr;
};

SimRun make_sim_run(PalletMode mode, const cell::CellConfig& config, const Scene& scene,
                    const CellTruth& truth, const Perception& perception, std::uint64_t seed);

/// The unloading; `cell` (optional) receives the finished cell, e.g. for a report.
UnloadResult run_pallet(PalletMode mode, const cell::CellConfig& config, const Scene& scene,
                        const CellTruth& truth, const Perception& perception, std::uint64_t seed,
                        SimRun* finished = nullptr);

/// A flow on a simulated cell, served to an external robot controller: when the robot reports a
/// successful pick, the simulator performs it too (move to the grasp, grip, lift), so the
/// scene the sensor sees next has the box removed.
class SimCellService : public cell::PickService {
 public:
  explicit SimCellService(SimRun run);
  cell::NextPick next_pick() override;
  void report_result(std::uint64_t id, bool ok, std::optional<double> vacuum_kpa) override;
  cell::PickCounters status() const override { return run_.flow->status(); }
  const SimRun& run() const { return run_; }

 private:
  SimRun run_;
  std::optional<cell::Grasp> outstanding_;
};

}  // namespace depal::sim
