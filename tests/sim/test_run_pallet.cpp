#include <gtest/gtest.h>

#include <variant>

#include "depal/sim/run_pallet.hpp"

namespace depal::sim {
namespace {

TEST(RunPallet, DeterministicForTheSameSeed) {
  const Scene s = random_pallet(PalletMode::layer2d, 11);
  const auto c = fit_cell_to_scene(cell::CellConfig::paper_setup(), s, PalletMode::layer2d);
  const auto a = run_pallet(PalletMode::layer2d, c, s, CellTruth::from(c), Perception::oracle(), 1);
  const auto b = run_pallet(PalletMode::layer2d, c, s, CellTruth::from(c), Perception::oracle(), 1);
  EXPECT_EQ(a.picked, static_cast<int>(s.boxes.size()));
  EXPECT_EQ(a.picked, b.picked);
  EXPECT_DOUBLE_EQ(a.robot_s, b.robot_s);
  // Picks per hour from robot time plus measured perception time.
  EXPECT_NEAR(a.picks_per_hour, 3600.0 * a.picked / (a.robot_s + a.perception_s), 1e-9);
  double cycles = 0;
  for (const auto& p : a.picks) cycles += p.cycle_s;
  EXPECT_LE(cycles, a.time_s + 1e-9);
}

// A robot controller driving the service: it performs every grasp and reports success; the
// simulated scene follows, so the flow sees the box gone at the next scan.
TEST(SimCellService, ExternalRobotUnloadsThePallet) {
  const Scene s = random_pallet(PalletMode::sweep3d, 3);
  const auto c = fit_cell_to_scene(cell::CellConfig::paper_setup(), s, PalletMode::sweep3d);
  SimCellService service(
      make_sim_run(PalletMode::sweep3d, c, s, CellTruth::from(c), Perception::oracle(), 1));
  int picks = 0;
  for (int n = 0; n < 100; ++n) {
    const cell::NextPick next = service.next_pick();
    if (std::holds_alternative<cell::PalletEmpty>(next)) break;
    ASSERT_TRUE(std::holds_alternative<cell::Grasp>(next))
        << std::get<cell::HumanIntervention>(next).reason;
    service.report_result(std::get<cell::Grasp>(next).id, true, 60.0);
    ++picks;
  }
  EXPECT_EQ(picks, static_cast<int>(s.boxes.size()));
  EXPECT_EQ(service.status().picked, s.boxes.size());
  for (const auto& b : service.run().cell->scene.boxes) EXPECT_FALSE(b.present);
}

}  // namespace
}  // namespace depal::sim
