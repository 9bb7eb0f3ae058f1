#include <gtest/gtest.h>

#include "depal/cell/layer_flow.hpp"
#include "depal/geometry/pose.hpp"
#include "depal/sim/oracle_perception.hpp"
#include "depal/sim/unload.hpp"

namespace depal::cell {
namespace {

sim::Scene layered(int layers) {
  sim::Scene s;
  for (int k = 0; k < layers; ++k)
    for (int ix = 0; ix < 3; ++ix)
      for (int iy = 0; iy < 2; ++iy) {
        sim::SceneBox b;
        b.box.size_mm = Vec3(350, 250, 150);
        b.box.T_world_box =
            make_pose(Vec3(-360 + 360.0 * ix, -127 + 254.0 * iy, 75 + 150.0 * k), Quat::Identity());
        s.boxes.push_back(b);
      }
  return s;
}

struct CellRig : sim::SimCell {
  explicit CellRig(sim::Scene s)
      : SimCell(CellConfig::paper_setup(), std::move(s),
                sim::CellTruth::from(CellConfig::paper_setup())) {}
  sim::SimLineScanner& scanner = line_scanner;
};

TEST(Layer2dFlow, FirstScanHeightIsEquationOne) {
  CellRig run(sim::Scene{});
  Layer2dFlow flow(run.config, {}, run.robot, run.gripper, run.scanner,
                   [](const PolarScan&) { return std::vector<LayerCorner>{}; });
  // T_h = Hh_max + H_p - L_h / 2 above the ground = 750 + 1000 - 75; pallet frame: minus H_p.
  EXPECT_DOUBLE_EQ(flow.first_scan_height() + run.config.base_height_mm, 750.0 + 1000.0 - 75.0);
  const Iso3 T = flow.scan_pose(500.0, 0);
  EXPECT_NEAR(T.linear().col(2).z(), 1.0, 1e-12);  // z_s up: scan plane parallel to the ground
  // y_s at 45 deg to the pallet sides, 300 mm off the corner.
  EXPECT_NEAR(std::abs(T.linear().col(1).x()), std::sqrt(0.5), 1e-12);
  EXPECT_NEAR((T.translation().head<2>() - Vec2(-550, -300)).norm(), 300.0, 1e-9);
}

TEST(Layer2dFlow, EmptyPalletDescendsLayerByLayerThenStops) {
  CellRig run(sim::Scene{});
  Layer2dFlow flow(run.config, {}, run.robot, run.gripper, run.scanner,
                   [](const PolarScan&) { return std::vector<LayerCorner>{}; });
  EXPECT_TRUE(std::holds_alternative<PalletEmpty>(flow.next_pick()));
  int descents = 0;
  for (const auto& s : flow.log().steps()) descents += s.kind == StepKind::kDescend;
  EXPECT_EQ(descents, 5);  // 675, 525, 375, 225, 75 mm, then below the pallet top
  EXPECT_EQ(flow.log().steps().back().kind, StepKind::kEmpty);
  EXPECT_TRUE(std::holds_alternative<PalletEmpty>(flow.next_pick()));
}

TEST(Layer2dFlow, NoCornerMeansTwoReviewMovesThenIntervention) {
  CellRig run(layered(1));
  Layer2dFlow flow(run.config, {}, run.robot, run.gripper, run.scanner,
                   [](const PolarScan&) { return std::vector<LayerCorner>{}; });
  const NextPick n = flow.next_pick();
  ASSERT_TRUE(std::holds_alternative<HumanIntervention>(n));
  EXPECT_NE(std::get<HumanIntervention>(n).reason.find("after 2 re-view moves"), std::string::npos);
  int reviews = 0;
  for (const auto& s : flow.log().steps()) reviews += s.kind == StepKind::kReview;
  EXPECT_EQ(reviews, 2);
  EXPECT_EQ(flow.status().interventions, 1u);
}

TEST(Layer2dFlow, UnloadsEveryBoxWithTheOrientationTest) {
  for (const bool turned : {false, true}) {
    CellRig run(layered(2));
    if (turned) {  // 4 boxes per layer turned by 90 deg: W along x, the other case
      run.scene.boxes.resize(8);
      for (size_t i = 0; i < 8; ++i)
        run.scene.boxes[i].box.T_world_box =
            make_pose(Vec3(-381.0 + 254.0 * (i % 4), -100.0, 75.0 + 150.0 * (i / 4)),
                      Quat(Eigen::AngleAxisd(kPi / 2, Vec3::UnitZ())));
    }
    const int count = turned ? 8 : 12;
    Layer2dFlow flow(run.config, {}, run.robot, run.gripper, run.scanner,
                     sim::oracle_layer_detector(run.scene, run.scanner));
    const auto result =
        sim::unload(flow, flow.log(), run.config, run.robot, run.gripper, run.scene);
    EXPECT_TRUE(result.pallet_empty);
    EXPECT_EQ(result.picked, count) << "turned " << turned;
    EXPECT_EQ(result.failed, 0);
    EXPECT_EQ(result.interventions, 0)
        << (result.intervention_reasons.empty() ? "" : result.intervention_reasons[0]);
    EXPECT_TRUE(result.left.empty());
    int tests = 0;
    for (const auto& s : flow.log().steps()) tests += s.kind == StepKind::kTest;
    EXPECT_EQ(tests, count);
    for (const auto& p : result.picks) {
      EXPECT_LT(p.grasp_offset_mm, 1.0);
      EXPECT_LT(p.grasp_yaw_error_deg, 0.1);
      EXPECT_GT(p.cycle_s, 1.0);
      EXPECT_LT(p.cycle_s, 10.0);
    }
    EXPECT_GT(result.picks_per_hour, 300.0);
  }
}

// The paper: boxes neatly layered but at arbitrary orientation within a layer.
TEST(Layer2dFlow, LayersAtAnArbitraryYaw) {
  for (const double yaw_deg : {30.0, -55.0}) {
    sim::Scene s;
    const Mat3 R = rot_z(deg2rad(yaw_deg));
    for (int k = 0; k < 2; ++k)
      for (const double u : {-177.0, 177.0}) {
        sim::SceneBox b;
        b.box.size_mm = Vec3(350, 250, 150);
        b.box.T_world_box.linear() = R;
        b.box.T_world_box.translation() = R * Vec3(u, 0, 0) + Vec3(0, 0, 75 + 150.0 * k);
        s.boxes.push_back(b);
      }
    CellRig run(s);
    Layer2dFlow flow(run.config, {}, run.robot, run.gripper, run.scanner,
                     sim::oracle_layer_detector(run.scene, run.scanner));
    const auto r = sim::unload(flow, flow.log(), run.config, run.robot, run.gripper, run.scene);
    EXPECT_EQ(r.picked, 4) << yaw_deg;
    EXPECT_EQ(r.interventions, 0) << (r.intervention_reasons.empty() ? ""
                                                                     : r.intervention_reasons[0]);
    for (const auto& p : r.picks) {
      EXPECT_LT(p.grasp_offset_mm, 1.0);
      EXPECT_LT(p.grasp_yaw_error_deg, 0.1);
    }
  }
}

TEST(Layer2dFlow, SideLengthEvidenceSkipsTheTest) {
  CellRig run(layered(1));
  Layer2dFlow flow(run.config, {}, run.robot, run.gripper, run.scanner,
                   sim::oracle_layer_detector(run.scene, run.scanner, true));
  const auto result = sim::unload(flow, flow.log(), run.config, run.robot, run.gripper, run.scene);
  EXPECT_EQ(result.picked, 6);
  for (const auto& p : result.picks) EXPECT_LT(p.grasp_offset_mm, 1.0);
  for (const auto& s : flow.log().steps())
    if (s.kind == StepKind::kTest) {
      EXPECT_NE(s.detail.find("without a test"), std::string::npos);
    }
}

TEST(Layer2dFlow, ProtocolMisuseThrows) {
  CellRig run(layered(1));
  Layer2dFlow flow(run.config, {}, run.robot, run.gripper, run.scanner,
                   sim::oracle_layer_detector(run.scene, run.scanner));
  const NextPick n = flow.next_pick();
  ASSERT_TRUE(std::holds_alternative<Grasp>(n));
  EXPECT_THROW(flow.next_pick(), std::logic_error);
  EXPECT_THROW(flow.report_result(std::get<Grasp>(n).id + 1, true, std::nullopt), std::logic_error);
  flow.report_result(std::get<Grasp>(n).id, false, 3.0);
  EXPECT_EQ(flow.status().failed, 1u);
}

}  // namespace
}  // namespace depal::cell
