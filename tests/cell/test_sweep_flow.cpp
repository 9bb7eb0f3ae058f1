#include <gtest/gtest.h>

#include <map>

#include "depal/cell/sweep_flow.hpp"
#include "depal/geometry/pose.hpp"
#include "depal/sim/oracle_perception.hpp"
#include "depal/sim/scenes3d.hpp"
#include "depal/sim/unload.hpp"
#include "support/sim_fixtures.hpp"

namespace depal::cell {
namespace {

CellConfig rig_config(const sim::Scene& s) {
  CellConfig c = CellConfig::paper_setup();
  c.pallet_size_mm = s.pallet.size_mm;
  c.base_height_mm = s.pallet.base_height_mm;
  c.sweep_step_mm = 20.0;  // coarser than the default: keeps the test fast
  return c;
}

sim::Scene jumbled_pile(int boxes, std::uint64_t seed) {
  sim::SceneGenConfig gen;
  gen.pallet_size_mm = Vec2(1100, 600);
  gen.jumbled_box_count = boxes;
  return sim::generate_scene(sim::SceneKind::jumbled, gen, seed);
}

struct CellRig : sim::SimCell {
  explicit CellRig(const sim::Scene& s)
      : SimCell(rig_config(s), s, sim::CellTruth::from(rig_config(s))) {}
  sim::SimSweepScanner& scanner = sweep_scanner;
};

TEST(TopFace, FindsTheUpwardFaceOfAnyBoxOrientation) {
  const Iso3 T = make_pose(Vec3(0, 0, 100), Quat(Eigen::AngleAxisd(kPi / 2, Vec3::UnitX())));
  const TopFace f = top_face(T, Vec3(400, 300, 200));  // box y axis points down after the turn
  EXPECT_TRUE(f.normal.isApprox(Vec3::UnitZ()));
  EXPECT_TRUE(f.centre.isApprox(Vec3(0, 0, 250)));
  EXPECT_EQ(f.long_mm, 400);
  EXPECT_EQ(f.short_mm, 200);
}

TEST(Sweep3dFlow, EmptyPalletIsEmpty) {
  CellRig rig(sim::Scene{});
  Sweep3dFlow flow(rig.config, {}, rig.robot, rig.gripper, rig.scanner,
                   sim::oracle_sweep_detector(rig.scene));
  EXPECT_TRUE(std::holds_alternative<PalletEmpty>(flow.next_pick()));
  EXPECT_EQ(flow.log().steps().back().kind, StepKind::kEmpty);
}

TEST(Sweep3dFlow, UnloadsJumbledPilesTopDown) {
  for (std::uint64_t seed : {1u, 2u}) {
    CellRig rig(jumbled_pile(8, seed));
    const int boxes = static_cast<int>(rig.scene.boxes.size());
    Sweep3dFlow flow(rig.config, {}, rig.robot, rig.gripper, rig.scanner,
                     sim::oracle_sweep_detector(rig.scene));
    const auto r = sim::unload(flow, flow.log(), rig.config, rig.robot, rig.gripper, rig.scene);
    EXPECT_TRUE(r.pallet_empty) << (r.intervention_reasons.empty() ? ""
                                                                   : r.intervention_reasons[0]);
    EXPECT_EQ(r.picked, boxes);
    EXPECT_EQ(r.failed, 0);
    for (const auto& p : r.picks) EXPECT_LT(p.grasp_offset_mm, 1.0);
    int reused = 0;
    for (const auto& s : flow.log().steps())
      reused += s.kind == StepKind::kResult && s.detail.find("re-used") != std::string::npos;
    EXPECT_GT(reused, 0) << "seed " << seed;
  }
}

// C rests on a small box B that it hides completely, B on a large box A that shows around C.
// After C is lifted the image must not be re-used: A now carries the uncovered B.
TEST(Sweep3dFlow, ResweepsAfterLiftingABoxThatMayHaveHiddenOthers) {
  sim::Scene s;
  const auto add = [&](Vec3 size, double z) {
    sim::SceneBox b;
    b.box.size_mm = size;
    b.box.T_world_box = make_pose(Vec3(0, 0, z + 0.5 * size.z()), Quat::Identity());
    s.boxes.push_back(b);
  };
  add(Vec3(600, 400, 100), 0);    // A
  add(Vec3(150, 150, 100), 100);  // B
  add(Vec3(300, 300, 100), 200);  // C
  CellRig rig(s);
  Sweep3dFlow flow(rig.config, {}, rig.robot, rig.gripper, rig.scanner,
                   sim::oracle_sweep_detector(rig.scene));
  const auto r = sim::unload(flow, flow.log(), rig.config, rig.robot, rig.gripper, rig.scene);
  EXPECT_EQ(r.picked, 3);
  EXPECT_EQ(r.failed, 0);
  ASSERT_EQ(r.picks.size(), 3u);
  EXPECT_EQ(r.picks[0].box, 2);
  EXPECT_EQ(r.picks[1].box, 1);
  EXPECT_EQ(r.picks[2].box, 0);
  bool said = false;
  for (const auto& st : flow.log().steps())
    said = said || st.detail.find("may have hidden boxes: re-sweep") != std::string::npos;
  EXPECT_TRUE(said);
}

TEST(Sweep3dFlow, UnverifiedDetectionsAreNeverActedOn) {
  CellRig rig(jumbled_pile(3, 5));
  Sweep3dFlow flow(rig.config, {}, rig.robot, rig.gripper, rig.scanner,
                   [&](const OrganizedCloud& c, const SweepView& v) {
                     auto d = sim::oracle_sweep_detector(rig.scene)(c, v);
                     for (auto& b : d) b.verified = false;
                     return d;
                   });
  const NextPick n = flow.next_pick();
  ASSERT_TRUE(std::holds_alternative<HumanIntervention>(n));
  EXPECT_NE(std::get<HumanIntervention>(n).reason.find("no verified box"), std::string::npos);
}

// Each sweep hands the detector the view it was taken from (the commanded start pose through
// the mount), and the flow tries every view direction before asking for help.
TEST(Sweep3dFlow, TriesEveryViewDirectionAndPassesEachSweepsGeometry) {
  CellRig rig(jumbled_pile(3, 5));
  std::vector<SweepView> seen;
  Sweep3dFlow flow(rig.config, {}, rig.robot, rig.gripper, rig.scanner,
                   [&](const OrganizedCloud&, const SweepView& v) {
                     seen.push_back(v);
                     return std::vector<BoxDetection>{};
                   });
  const NextPick n = flow.next_pick();
  ASSERT_TRUE(std::holds_alternative<HumanIntervention>(n));
  const std::vector<double> angles = Sweep3dFlowConfig{}.view_angles_deg;
  const size_t aimed = Sweep3dFlowConfig{}.aimed_view_angles_deg.size();
  EXPECT_NE(std::get<HumanIntervention>(n).reason.find(
                "no verified box in " + std::to_string(angles.size() + aimed) + " sweeps"),
            std::string::npos);
  ASSERT_EQ(seen.size(), angles.size() + aimed);
  for (size_t k = 0; k < angles.size(); ++k) {
    const Iso3 start = flow.sweep_start(static_cast<int>(k));
    EXPECT_TRUE(seen[k].T_pallet_sensor_start.isApprox(start, 1e-9)) << k;
    EXPECT_DOUBLE_EQ(seen[k].length_mm, flow.sweep_length(static_cast<int>(k)));
    const double a = deg2rad(angles[k]);
    EXPECT_LT((seen[k].motion() - Vec3(std::cos(a), std::sin(a), 0)).norm(), 1e-9) << k;
    // The path runs over the pallet centre and covers the pallet along the motion.
    EXPECT_LT(std::abs(start.translation().head<2>().dot(Vec2(-std::sin(a), std::cos(a)))), 1e-9);
    const Vec3 mid = start.translation() + 0.5 * seen[k].length_mm * seen[k].motion();
    EXPECT_LT(mid.head<2>().norm(), 1e-9);
  }
  int reviews = 0;
  for (const auto& st : flow.log().steps()) reviews += st.kind == StepKind::kReview;
  EXPECT_EQ(reviews, static_cast<int>(angles.size() + aimed) - 1);
}

// Boxes that only one view direction verifies are picked from that view, and the next cycle
// starts with it; a box the detector sees covered is never grasped.
TEST(Sweep3dFlow, PicksFromTheViewThatVerifiesAndNeverGraspsACoveredBox) {
  CellRig rig(jumbled_pile(4, 3));
  std::vector<double> view_y;
  bool covered = false;
  Sweep3dFlow flow(rig.config, {}, rig.robot, rig.gripper, rig.scanner,
                   [&](const OrganizedCloud& c, const SweepView& v) {
                     view_y.push_back(v.motion().y());
                     auto d = sim::oracle_sweep_detector(rig.scene)(c, v);
                     if (std::abs(v.motion().y() - 1.0) > 1e-9) d.clear();  // only across
                     for (auto& b : d) {
                       b.free = !covered;
                       b.not_free_reason = "points above it";
                     }
                     return d;
                   });
  const NextPick first = flow.next_pick();
  ASSERT_TRUE(std::holds_alternative<Grasp>(first));
  ASSERT_EQ(view_y.size(), 2u);  // along x (nothing), then across
  EXPECT_NEAR(view_y[1], 1.0, 1e-9);
  flow.report_result(std::get<Grasp>(first).id, false, 0.0);  // failed: re-sweep
  covered = true;
  view_y.clear();
  const NextPick second = flow.next_pick();
  ASSERT_TRUE(std::holds_alternative<HumanIntervention>(second));
  EXPECT_NE(std::get<HumanIntervention>(second).reason.find("none graspable"), std::string::npos);
  ASSERT_EQ(view_y.size(), Sweep3dFlowConfig{}.view_angles_deg.size() +
                               Sweep3dFlowConfig{}.aimed_view_angles_deg.size());
  EXPECT_NEAR(view_y[0], 1.0, 1e-9);  // the view that verified last goes first
  bool said = false;
  for (const auto& st : flow.log().steps())
    said = said || st.detail.find("sees something above it") != std::string::npos;
  EXPECT_TRUE(said);
}

// A detector that verifies every box (ground truth) but the boxes under one face, which it
// reports instead, unverified, with its joint-probe points: touching boxes could make it.
SweepDetector unsure_of(const sim::Scene& scene, const BoxDetection& face) {
  return [&scene, face](const OrganizedCloud& c, const SweepView& v) {
    auto d = sim::oracle_sweep_detector(scene)(c, v);
    if (std::erase_if(d, [&](const BoxDetection& b) {
          return (b.T_pallet_box.translation() - face.T_pallet_box.translation()).head<2>().norm() <
                 250.0;
        }) > 0)
      d.push_back(face);
    return d;
  };
}

BoxDetection unverified_carton(const Vec3& centre) {
  BoxDetection d;
  d.T_pallet_box = make_pose(centre, Quat::Identity());
  d.size_mm = Vec3(400, 300, 180);
  d.model = "carton";
  d.verified = false;
  d.probe_points_pallet = {centre + Vec3(0, 0, 90)};  // where two trays would meet
  return d;
}

int probes(const FlowLog& log, const std::string& outcome) {
  int n = 0;
  for (const auto& st : log.steps())
    n += st.kind == StepKind::kTest && st.detail.find("joint probe") != std::string::npos &&
         st.detail.find(outcome) != std::string::npos;
  return n;
}

// One carton whose top the detector cannot tell from two touching trays: the cup seals where
// their joint would run, so it is one box, and it is unloaded without a human.
TEST(Sweep3dFlow, GraspsAFaceTheJointProbeShowsToBeOneBox) {
  sim::Scene s;
  s.boxes.push_back(test::scene_box(Vec3(50, 20, 90), Vec3(400, 300, 180)));
  CellRig rig(s);
  Sweep3dFlow flow(rig.config, {}, rig.robot, rig.gripper, rig.scanner,
                   unsure_of(rig.scene, unverified_carton(Vec3(50, 20, 90))));
  const auto r = sim::unload(flow, flow.log(), rig.config, rig.robot, rig.gripper, rig.scene);
  EXPECT_EQ(r.picked, 1);
  EXPECT_EQ(r.failed, 0);
  EXPECT_EQ(r.interventions, 0);
  EXPECT_TRUE(r.pallet_empty);
  EXPECT_EQ(probes(flow.log(), "no joint under the cup"), 1);
}

// Two touching trays (2 mm apart) whose tops make a carton-sized face that the detector reports
// as an unverified carton: the cup across their joint leaks, so nothing is grasped and the help
// request says why. With the probe switched off the face is not acted on either.
TEST(Sweep3dFlow, NeverGraspsTouchingBoxesWhoseJointLeaks) {
  for (const bool probing : {true, false}) {
    sim::Scene s;
    s.boxes.push_back(test::scene_box(Vec3(-51, 0, 60), Vec3(200, 300, 120)));
    s.boxes.push_back(test::scene_box(Vec3(151, 0, 60), Vec3(200, 300, 120)));
    CellRig rig(s);
    Sweep3dFlowConfig config;
    config.joint_probes = probing;
    Sweep3dFlow flow(rig.config, config, rig.robot, rig.gripper, rig.scanner,
                     unsure_of(rig.scene, unverified_carton(Vec3(50, 0, 30))));
    const NextPick n = flow.next_pick();
    ASSERT_TRUE(std::holds_alternative<HumanIntervention>(n)) << probing;
    const std::string& why = std::get<HumanIntervention>(n).reason;
    EXPECT_EQ(why.find("leaked at the joint probe") != std::string::npos, probing) << why;
    EXPECT_EQ(probes(flow.log(), "leaking"), probing ? 1 : 0);
    for (const auto& b : rig.scene.boxes) EXPECT_TRUE(b.present);
    for (const auto& st : flow.log().steps()) EXPECT_NE(st.kind, StepKind::kChoice);
  }
  // The leak is the physics of the joint, not a missed face: at the probe the cup is in contact,
  // half on each tray.
  sim::Scene s;
  s.boxes.push_back(test::scene_box(Vec3(-51, 0, 60), Vec3(200, 300, 120)));
  s.boxes.push_back(test::scene_box(Vec3(151, 0, 60), Vec3(200, 300, 120)));
  CellRig rig(s);
  ASSERT_TRUE(
      rig.robot.move_linear(rig.config.T_base_pallet * tool_down_pose(Vec3(50, 0, 120), 0)).ok);
  const auto [box, on_face] = rig.gripper.contact();
  EXPECT_GE(box, 0);
  EXPECT_NEAR(on_face, 0.5, 0.05);
  EXPECT_LT(rig.gripper.vacuum_kpa(), 0.1 * rig.config.gripper.vacuum_threshold_kpa);
}

// A box near the pallet's edge that the detector verifies only from a sweep whose path passes
// within 30 mm of it: none of the pallet-centred views does (the nearest, at -22.5 deg, passes
// 61 mm away), the sweep over the load does, and the box is unloaded without a human.
TEST(Sweep3dFlow, ASweepOverTheLoadVerifiesWhatThePalletCentredViewsDoNot) {
  sim::Scene s;
  s.boxes.push_back(test::scene_box(Vec3(420, -240, 60), Vec3(200, 300, 120)));
  CellRig rig(s);
  Sweep3dFlow flow(rig.config, {}, rig.robot, rig.gripper, rig.scanner,
                   [&](const OrganizedCloud& c, const SweepView& v) {
                     auto d = sim::oracle_sweep_detector(rig.scene)(c, v);
                     std::erase_if(d, [&](const BoxDetection& b) {
                       const Vec3 off =
                           b.T_pallet_box.translation() - v.T_pallet_sensor_start.translation();
                       return (off - off.dot(v.motion()) * v.motion()).head<2>().norm() > 30.0;
                     });
                     return d;
                   });
  const auto r = sim::unload(flow, flow.log(), rig.config, rig.robot, rig.gripper, rig.scene);
  EXPECT_EQ(r.picked, 1);
  EXPECT_EQ(r.interventions, 0);
  EXPECT_TRUE(r.pallet_empty);
  ASSERT_EQ(r.picks.size(), 1u);
  EXPECT_LT(r.picks[0].grasp_offset_mm, 1.0);
  bool aimed = false;
  for (const auto& st : flow.log().steps())
    aimed = aimed || (st.kind == StepKind::kReview &&
                      st.detail.find("over the load at") != std::string::npos);
  EXPECT_TRUE(aimed);
}

// A tray with a taller carton 10 mm beside it. A carton the detector missed there could rest on
// the tray's edge, so the tray is not grasped while that carton is unexplained; detected, the
// carton goes first (the highest) and then the tray; 100 mm away it does not matter.
TEST(Sweep3dFlow, NeverGraspsABoxThatAHigherUndetectedNeighbourMayRestOn) {
  for (const double gap : {10.0, 100.0})
    for (const bool carton_seen : {false, true}) {
      sim::Scene s;
      s.boxes.push_back(test::scene_box(Vec3(0, 0, 60), Vec3(300, 200, 120)));
      s.boxes.push_back(test::scene_box(Vec3(150 + gap + 150, 0, 90), Vec3(300, 400, 180)));
      CellRig rig(s);
      Sweep3dFlowConfig config;
      config.view_angles_deg = {0.0};
      config.aimed_view_angles_deg = {};
      Sweep3dFlow flow(rig.config, config, rig.robot, rig.gripper, rig.scanner,
                       [&](const OrganizedCloud& c, const SweepView& v) {
                         auto d = sim::oracle_sweep_detector(rig.scene)(c, v);
                         if (!carton_seen)
                           std::erase_if(d, [](const BoxDetection& b) {
                             return b.T_pallet_box.translation().x() > 100.0;
                           });
                         return d;
                       });
      const NextPick n = flow.next_pick();
      const std::string what =
          "gap " + std::to_string(gap) + " seen " + std::to_string(carton_seen);
      if (gap < 50.0 && !carton_seen) {
        ASSERT_TRUE(std::holds_alternative<HumanIntervention>(n)) << what;
        bool said = false;
        for (const auto& st : flow.log().steps())
          said = said ||
                 st.detail.find("a box the detector missed may rest on it") != std::string::npos;
        EXPECT_TRUE(said) << what;
        continue;
      }
      ASSERT_TRUE(std::holds_alternative<Grasp>(n)) << what;
      const Iso3 T = rig.config.T_base_pallet.inverse() * std::get<Grasp>(n).T_base_tool;
      EXPECT_NEAR(T.translation().z(), carton_seen ? 180.0 : 120.0, 1.0) << what;
    }
}

}  // namespace
}  // namespace depal::cell
