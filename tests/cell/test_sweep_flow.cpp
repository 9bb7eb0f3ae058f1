#include <gtest/gtest.h>

#include <map>

#include "depal/cell/sweep_flow.hpp"
#include "depal/geometry/pose.hpp"
#include "depal/sim/oracle_perception.hpp"
#include "depal/sim/scenes3d.hpp"
#include "depal/sim/unload.hpp"

namespace depal::cell {
namespace {

CellConfig rig_config(const sim::Scene& s) {
  CellConfig c = CellConfig::paper_setup();
  c.pallet_size_mm = s.pallet.size_mm;
  c.base_height_mm = s.pallet.base_height_mm;
  c.sweep_step_mm = 20.0;  // coarser than the default: keeps the test fast
  return c;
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
  Sweep3dFlow flow(rig.config, {}, rig.robot, rig.scanner, sim::oracle_sweep_detector(rig.scene));
  EXPECT_TRUE(std::holds_alternative<PalletEmpty>(flow.next_pick()));
  EXPECT_EQ(flow.log().steps().back().kind, StepKind::kEmpty);
}

TEST(Sweep3dFlow, UnloadsJumbledPilesTopDown) {
  sim::SceneGenConfig gen;
  gen.pallet_size_mm = Vec2(1100, 600);
  gen.jumbled_box_count = 8;
  for (std::uint64_t seed : {1u, 2u}) {
    CellRig rig(sim::generate_scene(sim::SceneKind::jumbled, gen, seed));
    const int boxes = static_cast<int>(rig.scene.boxes.size());
    Sweep3dFlow flow(rig.config, {}, rig.robot, rig.scanner, sim::oracle_sweep_detector(rig.scene));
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
  Sweep3dFlow flow(rig.config, {}, rig.robot, rig.scanner, sim::oracle_sweep_detector(rig.scene));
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
  sim::SceneGenConfig gen;
  gen.pallet_size_mm = Vec2(1100, 600);
  gen.jumbled_box_count = 3;
  CellRig rig(sim::generate_scene(sim::SceneKind::jumbled, gen, 5));
  Sweep3dFlow flow(rig.config, {}, rig.robot, rig.scanner, [&](const OrganizedCloud& c) {
    auto d = sim::oracle_sweep_detector(rig.scene)(c);
    for (auto& b : d) b.verified = false;
    return d;
  });
  const NextPick n = flow.next_pick();
  ASSERT_TRUE(std::holds_alternative<HumanIntervention>(n));
  EXPECT_NE(std::get<HumanIntervention>(n).reason.find("no verified box"), std::string::npos);
}

}  // namespace
}  // namespace depal::cell
