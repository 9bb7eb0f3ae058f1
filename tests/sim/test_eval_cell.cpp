#include <gtest/gtest.h>

#include <set>

#include "depal/cell/perception.hpp"
#include "depal/geometry/pose.hpp"
#include "depal/sim/eval_cell.hpp"
#include "depal/sim/scenes3d.hpp"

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

// A tray on a carton, and a flow whose detector hides every box from the cell: the carton is
// left "under another box", the tray with the reason the detector's own results give (it sees
// the tray), from the sweeps of the scene as it is; records of an earlier scene are dropped.
TEST(EvalCell, ExplainsEveryLeftBoxFromTheSweepsOfTheFinalScene) {
  const auto models = SceneGenConfig::default_models();
  Scene scene;
  const auto add = [&](int model, double z) {
    SceneBox b;
    b.box.size_mm = models[static_cast<size_t>(model)].size_mm;
    b.box.T_world_box = make_pose(Vec3(50, 20, z + 0.5 * b.box.size_mm.z()),
                                  Quat(Eigen::AngleAxisd(0.3, Vec3::UnitZ())));
    b.model = models[static_cast<size_t>(model)].name;
    scene.boxes.push_back(b);
  };
  add(0, 0.0);                    // carton
  add(1, models[0].size_mm.z());  // tray on it
  const cell::CellConfig c = cell::CellConfig::paper_setup();
  SimCell sim(c, scene, CellTruth::from(c));
  auto detector = cell::make_sweep_detector(
      models,
      [&](const algo::Detect3dResult& r, const cell::SweepView& v,
          const std::shared_ptr<const algo::ModelDatabase>& db) { sim.record_sweep(r, v, db); });
  cell::Sweep3dFlow flow(c, {}, sim.robot, sim.gripper, sim.sweep_scanner,
                         [&](const OrganizedCloud& cloud, const cell::SweepView& v) {
                           detector(cloud, v);
                           return std::vector<cell::BoxDetection>{};
                         });
  ASSERT_TRUE(std::holds_alternative<cell::HumanIntervention>(flow.next_pick()));
  EXPECT_EQ(sim.sweeps_of_scene.size(), cell::Sweep3dFlowConfig{}.view_angles_deg.size() +
                                            cell::Sweep3dFlowConfig{}.aimed_view_angles_deg.size());
  const std::vector<LeftBox> left = explain_left_boxes(sim);
  ASSERT_EQ(left.size(), 2u);
  EXPECT_EQ(left[0].index, 0);
  EXPECT_EQ(left[0].reason, "under_another_box");
  EXPECT_EQ(left[0].detail, "box 1 lies on it");
  EXPECT_EQ(left[1].index, 1);
  const std::set<std::string> stages{"verified_not_grasped", "verified_off_pose", "no_hypothesis",
                                     "no_vertex", "no_edge_lines"};
  EXPECT_TRUE(stages.count(left[1].reason) || left[1].reason.rfind("rejected_", 0) == 0)
      << left[1].reason;
  EXPECT_NE(left[1].detail.find("(sweep at "), std::string::npos) << left[1].detail;
  // The tray lifted: the next sweep starts a new record set.
  sim.scene.boxes[1].present = false;
  sim.record_sweep(sim.sweeps_of_scene.front().result, sim.sweeps_of_scene.front().view,
                   sim.sweeps_of_scene.front().db);
  EXPECT_EQ(sim.sweeps_of_scene.size(), 1u);
}

TEST(EvalCell, LeftBoxesWithoutDetectorRecordsSaySo) {
  Scene scene;
  SceneBox b;
  b.box.size_mm = Vec3(300, 200, 120);
  b.box.T_world_box = make_pose(Vec3(0, 0, 60), Quat::Identity());
  scene.boxes.push_back(b);
  const cell::CellConfig c = cell::CellConfig::paper_setup();
  const SimCell sim(c, scene, CellTruth::from(c));
  const std::vector<LeftBox> left = explain_left_boxes(sim);
  ASSERT_EQ(left.size(), 1u);
  EXPECT_EQ(left[0].reason, "no_detector_record");
}

}  // namespace
}  // namespace depal::sim
