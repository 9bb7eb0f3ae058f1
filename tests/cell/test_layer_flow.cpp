#include <gtest/gtest.h>

#include "depal/cell/layer_flow.hpp"
#include "depal/geometry/pose.hpp"
#include "depal/sim/unload.hpp"

namespace depal::cell {
namespace {

// Test double for issue 2's corner detector, from the simulator's truth: the convex corner of
// every box cut by the scan plane whose two faces both face the sensor and whose corner point is
// in line of sight. It tests the flow's decisions, not perception.
struct TruthDetector {
  const sim::Scene& scene;
  const sim::SimLineScanner& scanner;
  bool report_lengths = false;
  std::vector<LayerCorner> operator()(const PolarScan&) const {
    const Iso3 T_ps = scanner.T_pallet_sensor();
    const Vec3 s = T_ps.translation();
    std::vector<LayerCorner> out;
    for (size_t i = 0; i < scene.boxes.size(); ++i) {
      const auto& b = scene.boxes[i];
      if (!b.present) continue;
      const Vec3 c = b.box.centre(), h = b.box.half();
      if (std::abs(s.z() - c.z()) > h.z()) continue;
      const Mat3 R = b.box.T_world_box.linear();
      for (int sx : {-1, 1})
        for (int sy : {-1, 1}) {
          const Vec3 ax = sx * R.col(0), ay = sy * R.col(1);
          Vec3 k = c + h.x() * ax + h.y() * ay;
          k.z() = s.z();
          // Both faces at the corner must face the sensor.
          if ((s - k).dot(ax) <= 0 || (s - k).dot(ay) <= 0) continue;
          const Vec3 dir = (k - s).normalized();
          const auto hit = sim::raycast(scene, s, dir, 1e5);
          if (!hit || hit->what != static_cast<int>(i) || hit->distance_mm < (k - s).norm() - 2.0)
            continue;
          LayerCorner lc;
          const Vec3 kp = T_ps.inverse() * k;
          lc.p_sensor = kp.head<2>();
          lc.side_a = (T_ps.linear().transpose() * -ax).head<2>().normalized();
          lc.side_b = (T_ps.linear().transpose() * -ay).head<2>().normalized();
          if (report_lengths) {
            lc.seen_a_mm = 2 * h.y();
            lc.seen_b_mm = 2 * h.x();
          }
          out.push_back(lc);
        }
    }
    return out;
  }
};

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

struct CellRig {
  CellConfig cell = CellConfig::paper_setup();
  sim::Scene scene;
  sim::SimRobot robot{cell.workspace, cell.motion,
                      cell.T_base_pallet* tool_down_pose(Vec3(0, 600, 700), 0)};
  sim::SimGripper gripper{cell.gripper, sim::CellTruth::from(cell), robot, scene};
  sim::SimLineScanner scanner{sim::LmsConfig::lms200_paper(), sim::CellTruth::from(cell), robot,
                              scene};
  explicit CellRig(sim::Scene s) : scene(std::move(s)) {}
};

TEST(Layer2dFlow, FirstScanHeightIsEquationOne) {
  CellRig run(sim::Scene{});
  Layer2dFlow flow(run.cell, {}, run.robot, run.gripper, run.scanner,
                   [](const PolarScan&) { return std::vector<LayerCorner>{}; });
  // T_h = Hh_max + H_p - L_h / 2 above the ground = 750 + 1000 - 75; pallet frame: minus H_p.
  EXPECT_DOUBLE_EQ(flow.first_scan_height() + run.cell.base_height_mm, 750.0 + 1000.0 - 75.0);
  const Iso3 T = flow.scan_pose(500.0, 0);
  EXPECT_NEAR(T.linear().col(2).z(), 1.0, 1e-12);  // z_s up: scan plane parallel to the ground
  // y_s at 45 deg to the pallet sides, 300 mm off the corner.
  EXPECT_NEAR(std::abs(T.linear().col(1).x()), std::sqrt(0.5), 1e-12);
  EXPECT_NEAR((T.translation().head<2>() - Vec2(-550, -300)).norm(), 300.0, 1e-9);
}

TEST(Layer2dFlow, EmptyPalletDescendsLayerByLayerThenStops) {
  CellRig run(sim::Scene{});
  Layer2dFlow flow(run.cell, {}, run.robot, run.gripper, run.scanner,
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
  Layer2dFlow flow(run.cell, {}, run.robot, run.gripper, run.scanner,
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
    Layer2dFlow flow(run.cell, {}, run.robot, run.gripper, run.scanner,
                     TruthDetector{run.scene, run.scanner});
    const auto result = sim::unload(flow, flow.log(), run.cell, run.robot, run.gripper, run.scene);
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

TEST(Layer2dFlow, SideLengthEvidenceSkipsTheTest) {
  CellRig run(layered(1));
  Layer2dFlow flow(run.cell, {}, run.robot, run.gripper, run.scanner,
                   TruthDetector{run.scene, run.scanner, true});
  const auto result = sim::unload(flow, flow.log(), run.cell, run.robot, run.gripper, run.scene);
  EXPECT_EQ(result.picked, 6);
  for (const auto& s : flow.log().steps())
    if (s.kind == StepKind::kTest) {
      EXPECT_NE(s.detail.find("without a test"), std::string::npos);
    }
}

TEST(Layer2dFlow, ProtocolMisuseThrows) {
  CellRig run(layered(1));
  Layer2dFlow flow(run.cell, {}, run.robot, run.gripper, run.scanner,
                   TruthDetector{run.scene, run.scanner});
  const NextPick n = flow.next_pick();
  ASSERT_TRUE(std::holds_alternative<Grasp>(n));
  EXPECT_THROW(flow.next_pick(), std::logic_error);
  EXPECT_THROW(flow.report_result(std::get<Grasp>(n).id + 1, true, std::nullopt), std::logic_error);
  flow.report_result(std::get<Grasp>(n).id, false, 3.0);
  EXPECT_EQ(flow.status().failed, 1u);
}

}  // namespace
}  // namespace depal::cell
