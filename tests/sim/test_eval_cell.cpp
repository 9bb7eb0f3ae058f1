#include <gtest/gtest.h>

#include "depal/sim/eval_cell.hpp"

namespace depal::sim {
namespace {

TEST(EvalCell, LayeredPalletsWithOraclePerceptionMeetTheBars) {
  const PalletEval e = evaluate_pallets(PalletMode::layer2d, 5, 1, Perception::oracle());
  EXPECT_EQ(e.pallets, 5);
  EXPECT_EQ(e.picked, e.boxes);
  EXPECT_EQ(e.left, 0);
  EXPECT_EQ(e.held_down_attempts, 0);
  EXPECT_EQ(e.off_face_grasps, 0);
  EXPECT_LT(e.offset_mean_mm, 1.0);
  EXPECT_EQ(e.interventions, 0);
  EXPECT_GT(e.picks_per_hour, 300.0);
  EXPECT_LT(e.perception_fraction, 0.01);
}

TEST(EvalCell, CalibrationBar) {
  const CalibrationEval c = evaluate_calibration(1000, 7);
  EXPECT_EQ(c.trials, 1000);
  EXPECT_EQ(c.refused, 0);
  EXPECT_LE(c.rotation_mean_deg, 0.3);
  EXPECT_LE(c.translation_mean_mm, 2.0);
  EXPECT_GT(c.rotation_mean_deg, 0.0);  // the noise is really there
}

TEST(EvalCell, Table3WithOraclePerceptionIsTheCalibrationError) {
  const Table3Eval t = evaluate_table3(Perception::oracle(), 3, 3);
  ASSERT_EQ(t.rows.size(), 15u);
  for (const auto& r : t.rows) EXPECT_EQ(r.missed, 0);
  EXPECT_LE(t.position_mean_mm, 5.0);
  EXPECT_LE(t.orientation_mean_deg, 1.0);
  EXPECT_GT(t.position_mean_mm, 0.0);
}

}  // namespace
}  // namespace depal::sim
