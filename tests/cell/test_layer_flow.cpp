#include <gtest/gtest.h>

#include "depal/cell/layer_flow.hpp"
#include "depal/cell/perception.hpp"
#include "depal/geometry/pose.hpp"
#include "depal/sim/oracle_perception.hpp"
#include "depal/sim/pallets.hpp"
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
                   [](const PolarScan&) { return LayerDetection{}; });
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
                   [](const PolarScan&) { return LayerDetection{}; });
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
                   [](const PolarScan&) { return LayerDetection{}; });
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

// The real 2D detector (algo::analyse_layer_scan) on the LMS200 model with its noise: the same
// pallets unload with grasps on the top-face centre within a few mm.
TEST(Layer2dFlow, RealDetectorUnloadsTightLayers) {
  for (const bool turned : {false, true}) {
    CellRig run(layered(2));
    if (turned)
      for (auto& b : run.scene.boxes)
        b.box.T_world_box.linear() = rot_z(deg2rad(90.0)) * b.box.T_world_box.linear();
    if (turned) {  // 4 boxes per layer, W along x, 2 mm gaps (below the sensor's resolution)
      run.scene.boxes.resize(8);
      for (size_t i = 0; i < 8; ++i)
        run.scene.boxes[i].box.T_world_box.translation() =
            Vec3(-378.0 + 252.0 * (i % 4), -100.0, 75.0 + 150.0 * (i / 4));
    }
    Layer2dFlow flow(run.config, {}, run.robot, run.gripper, run.scanner, make_layer_detector());
    const auto r = sim::unload(flow, flow.log(), run.config, run.robot, run.gripper, run.scene);
    EXPECT_TRUE(r.pallet_empty);
    EXPECT_EQ(r.picked, turned ? 8 : 12);
    EXPECT_EQ(r.failed, 0);
    EXPECT_EQ(r.interventions, 0) << (r.intervention_reasons.empty() ? ""
                                                                     : r.intervention_reasons[0]);
    for (const auto& p : r.picks) {
      EXPECT_LT(p.grasp_offset_mm, 8.0);
      EXPECT_LT(p.grasp_yaw_error_deg, 2.0);
    }
  }
}

// A side seen longer than W may be two W sides of a row (gaps below the resolution): the flow
// does not take the case from it but tests. The corner claims its first side is 2W + 2 long
// while it is a W side (case A).
TEST(Layer2dFlow, SeenSideLengthsDoNotSettleTheCase) {
  sim::Scene s;
  sim::SceneBox b;
  b.box.size_mm = Vec3(350, 250, 150);
  b.box.T_world_box = make_pose(Vec3(-300, 0, 75), Quat(Eigen::AngleAxisd(kPi / 2, Vec3::UnitZ())));
  s.boxes.push_back(b);
  CellRig run(s);
  auto truth = sim::oracle_layer_detector(run.scene, run.scanner);
  Layer2dFlow flow(run.config, {}, run.robot, run.gripper, run.scanner, [&](const PolarScan& scan) {
    LayerDetection d = truth(scan);
    for (auto& k : d.corners)
      for (int i = 0; i < 2; ++i)
        if (k.side_length_mm[static_cast<size_t>(i)] < 300.0)
          k.side_length_mm[static_cast<size_t>(i)] = 502.0;
    return d;
  });
  const auto r = sim::unload(flow, flow.log(), run.config, run.robot, run.gripper, run.scene);
  ASSERT_EQ(r.picked, 1);
  EXPECT_LT(r.picks[0].grasp_offset_mm, 1.0);
  int vacuum_tests = 0;
  for (const auto& st : flow.log().steps())
    vacuum_tests += st.kind == StepKind::kTest && st.detail.find("vacuum") != std::string::npos;
  EXPECT_EQ(vacuum_tests, 1);
}

// The scan itself refutes a case when it sees points where that case's box would stand, and a
// corner whose box fits in neither case is refused (never sent to the robot).
TEST(Layer2dFlow, ScanPointsInsideAFootprintRuleOutItsCase) {
  struct FixedScanner : LineScanner {
    PolarScan scan_;
    PolarScan scan() override { return scan_; }
    double scan_time_s() const override { return 0.013; }
  };
  CellRig run(sim::Scene{});
  FixedScanner scanner;
  // Points in the sensor frame along a ray at 0 deg, 100..400 mm beyond a corner at (600, 0) whose
  // sides run at +-45 deg: inside the 350 x 250 footprint only where x_c reaches L (case B).
  auto beam = [](const Vec2& p) { return Beam{std::atan2(p.y(), p.x()), p.norm()}; };
  const Vec2 k(600.0, 0.0);
  const Vec2 xc = Vec2(1, 1).normalized(), yc = Vec2(1, -1).normalized();
  for (int i = 0; i < 5; ++i)
    scanner.scan_.beams.push_back(beam(k + (280.0 + 5 * i) * xc + 100 * yc));
  algo::Corner corner;
  corner.position = k;
  corner.side_rad = {std::atan2(xc.y(), xc.x()), std::atan2(yc.y(), yc.x())};
  Layer2dFlow flow(run.config, {}, run.robot, run.gripper, scanner, [&](const PolarScan&) {
    return LayerDetection{{corner}, {}};
  });
  const NextPick n = flow.next_pick();
  ASSERT_TRUE(std::holds_alternative<Grasp>(n));
  bool ruled_out = false;
  for (const auto& st : flow.log().steps())
    ruled_out = ruled_out || st.detail.find("rules out case") != std::string::npos;
  EXPECT_TRUE(ruled_out);
  const Iso3 T_ps = flow.scan_pose(flow.scan_height(), 0);
  const Iso3 T = run.config.T_base_pallet.inverse() * std::get<Grasp>(n).T_base_tool;
  // Case A: x_c = W, y_c = L; G = corner + (W/2) x_c + (L/2) y_c, at the layer top.
  const Vec2 g = k + 125.0 * xc + 175.0 * yc;
  const Vec3 G = T_ps * Vec3(g.x(), g.y(), 75.0);
  EXPECT_LT((T.translation() - G).norm(), 1e-6);
  flow.report_result(std::get<Grasp>(n).id, true, 70.0);
  // Points inside both footprints: refused, and nothing else to do: intervention.
  for (int i = 0; i < 5; ++i)
    scanner.scan_.beams.push_back(beam(k + (100.0 + 5 * i) * xc + 100 * yc));
  const NextPick m = flow.next_pick();
  ASSERT_TRUE(std::holds_alternative<HumanIntervention>(m));
  EXPECT_NE(std::get<HumanIntervention>(m).reason.find("no verified box corner"),
            std::string::npos);
  int refusals = 0, detections = 0;
  for (const auto& st : flow.log().steps()) {
    if (st.kind == StepKind::kResult) refusals = detections = 0;  // count the second call only
    detections += st.kind == StepKind::kDetect;
    refusals +=
        st.kind == StepKind::kRefuse && st.detail.find("inside its footprint") != std::string::npos;
  }
  EXPECT_GE(detections, 1);
  EXPECT_EQ(refusals, detections);  // every view that saw the corner refused it
}

// A lone box turned 56 deg in the layer: from the corner view and both predefined re-view moves
// one of its faces meets the beams at grazing incidence and the detector reports no corner; the
// re-view aimed along the bisector of the longest face's end sees it. (At 47.7 deg, the pose
// used before the 2D detector read sparse grazing sides, re-view move 1 finds the corner.)
TEST(Layer2dFlow, AimedReviewFindsACornerThePredefinedViewsMiss) {
  for (const bool aimed : {false, true}) {
    sim::Scene s;
    sim::SceneBox b;
    b.box.size_mm = Vec3(433, 265, 161);
    b.box.T_world_box =
        make_pose(Vec3(-343.7, -48.2, 80.5), Quat(Eigen::AngleAxisd(deg2rad(56.0), Vec3::UnitZ())));
    s.boxes.push_back(b);
    sim::SimCell run(sim::fit_cell_to_scene(CellConfig::paper_setup(), s, sim::PalletMode::layer2d),
                     s, sim::CellTruth::from(CellConfig::paper_setup()));
    Layer2dFlowConfig config;
    config.aimed_review = aimed;
    Layer2dFlow flow(run.config, config, run.robot, run.gripper, run.line_scanner,
                     make_layer_detector());
    const auto r = sim::unload(flow, flow.log(), run.config, run.robot, run.gripper, run.scene);
    int aimed_views = 0;
    for (const auto& st : flow.log().steps())
      aimed_views += st.detail.find("re-view aimed") != std::string::npos;
    EXPECT_EQ(aimed_views, aimed ? 1 : 0);
    EXPECT_EQ(r.picked, aimed ? 1 : 0);
    EXPECT_EQ(r.interventions, aimed ? 0 : 1);
    if (aimed) {
      ASSERT_EQ(r.picks.size(), 1u);
      EXPECT_LT(r.picks[0].grasp_offset_mm, 8.0);
    }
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
