#include <gtest/gtest.h>

#include <algorithm>

#include "depal/cell/perception.hpp"
#include "depal/geometry/pose.hpp"
#include "depal/sim/oracle_perception.hpp"
#include "depal/sim/pallets.hpp"
#include "depal/sim/scenes3d.hpp"
#include "depal/sim/sim_cell.hpp"
#include "depal/sim/unload.hpp"
#include "support/sim_fixtures.hpp"

namespace depal::cell {
namespace {

// A lone box on the pallet is found by the cell's sweeps at its pose, through the detector's
// swept-ray model of the sweep that took the image. The carton along x: a carton top (400 x 300)
// could also be two touching trays whose joint runs across the paper's sweep, where no scan line
// crosses it; the sweep across the pallet sees that there is none.
TEST(SweepDetector, FindsALoneBoxAtItsPoseInTheCellsSweeps) {
  const auto models = sim::SceneGenConfig::default_models();
  const CellConfig c = CellConfig::paper_setup();
  for (const auto& [model, yaw] : {std::pair{1, 0.2}, std::pair{0, 0.0}}) {
    sim::Scene scene;
    sim::SceneBox b;
    b.box.size_mm = models[static_cast<size_t>(model)].size_mm;
    b.box.T_world_box = make_pose(Vec3(60, -40, 0.5 * b.box.size_mm.z()),
                                  Quat(Eigen::AngleAxisd(yaw, Vec3::UnitZ())));
    b.model = models[static_cast<size_t>(model)].name;
    scene.boxes.push_back(b);
    sim::SimCell cell(c, scene, sim::CellTruth::from(c));
    Sweep3dFlow flow(c, {}, cell.robot, cell.gripper, cell.sweep_scanner,
                     make_sweep_detector(models));
    const NextPick n = flow.next_pick();
    ASSERT_TRUE(std::holds_alternative<Grasp>(n)) << b.model;
    const Iso3 T = c.T_base_pallet.inverse() * std::get<Grasp>(n).T_base_tool;
    // The bar: 5 mm on average, 15 mm at most.
    EXPECT_LT((T.translation() - Vec3(60, -40, b.box.size_mm.z())).norm(), 10.0) << b.model;
  }
}

// With the real detector: two trays touching without a gap, whose tops make a carton-sized face,
// are never grasped as one carton (the detector refuses the face, or reports it for the joint
// probe, whose cup across the joint leaks: at main fc0b2f0 that, then a help request that says
// so), and a carton on two trays beside a carton on the pallet, whose top the detector cannot
// tell from two trays by what it stands on, is unloaded, all of it, without a human (at fc0b2f0
// the joint probe seals on it).
TEST(SweepDetector, TouchingBoxesAreNeverGraspedAsOneAndOneBoxIsProbedFree) {
  const auto models = sim::SceneGenConfig::default_models();
  const CellConfig c = CellConfig::paper_setup();
  const Vec3 tray(200, 300, 120), carton(400, 300, 180);
  {
    sim::Scene scene;
    scene.boxes.push_back(test::scene_box(Vec3(-100, 50, 60), tray, Mat3::Identity(), "tray"));
    scene.boxes.push_back(test::scene_box(Vec3(100, 50, 60), tray, Mat3::Identity(), "tray"));
    sim::SimCell cell(c, scene, sim::CellTruth::from(c));
    Sweep3dFlow flow(c, {}, cell.robot, cell.gripper, cell.sweep_scanner,
                     make_sweep_detector(models));
    const auto r = sim::unload(flow, flow.log(), c, cell.robot, cell.gripper, cell.scene);
    EXPECT_EQ(r.failed, 0);
    for (const std::string& why : r.intervention_reasons)
      EXPECT_NE(why.find("leaked at the joint probe"), std::string::npos) << why;
    for (const auto& p : r.picks) EXPECT_LT(p.grasp_offset_mm, 15.0);
    for (const auto& st : flow.log().steps())
      if (st.kind == StepKind::kChoice) {
        EXPECT_EQ(st.detail.find("'carton'"), std::string::npos);
      }
  }
  sim::Scene scene;
  scene.boxes.push_back(test::scene_box(Vec3(-201, -20, 60), tray, Mat3::Identity(), "tray"));
  scene.boxes.push_back(test::scene_box(Vec3(1, -20, 60), tray, Mat3::Identity(), "tray"));
  scene.boxes.push_back(test::scene_box(Vec3(-100, -20, 210), carton, Mat3::Identity(), "carton"));
  scene.boxes.push_back(test::scene_box(Vec3(256, 10, 90), carton, rot_z(kPi / 2), "carton"));
  sim::SimCell cell(c, scene, sim::CellTruth::from(c));
  Sweep3dFlow flow(c, {}, cell.robot, cell.gripper, cell.sweep_scanner,
                   make_sweep_detector(models));
  const auto r = sim::unload(flow, flow.log(), c, cell.robot, cell.gripper, cell.scene);
  EXPECT_TRUE(r.pallet_empty);
  EXPECT_EQ(r.picked, 4);
  EXPECT_EQ(r.failed, 0);
  EXPECT_EQ(r.interventions, 0);
  for (const auto& p : r.picks) EXPECT_LT(p.grasp_offset_mm, 15.0);
}

// Pallet 3 of `eval-cell --mode sweep3d` after its first three picks, in the sweep that gave
// its fourth: a tray standing on its side (top 300 x 120, 200 mm tall) was grasped 48.3 mm off
// its top-face centre at main d2e08b1. Its true pose was refused (rays through the unrefined
// hypothesis' volume); a tray on its end (top 200 x 120) at one end of that face then verified,
// its side 100 mm inside the face backed by range noise (two face pixels 20 mm apart). Every
// grasp must lie on a box's top-face centre.
TEST(SweepDetector, NoGraspOnAHypothesisShiftedAlongAFlatFace) {
  sim::Scene scene = sim::random_pallet(sim::PalletMode::sweep3d, 3);
  ASSERT_EQ(scene.boxes.size(), 9u);
  for (int lifted : {8, 7, 4}) scene.boxes.erase(scene.boxes.begin() + lifted);
  const CellConfig c =
      sim::fit_cell_to_scene(CellConfig::paper_setup(), scene, sim::PalletMode::sweep3d);
  sim::SimCell cell(c, scene, sim::CellTruth::from(c), 6);  // the noise of that sweep
  Sweep3dFlow flow(c, {}, cell.robot, cell.gripper, cell.sweep_scanner,
                   make_sweep_detector(sim::SceneGenConfig::default_models()));
  const NextPick n = flow.next_pick();
  ASSERT_TRUE(std::holds_alternative<Grasp>(n));
  const Vec3 at = (c.T_base_pallet.inverse() * std::get<Grasp>(n).T_base_tool).translation();
  double nearest = 1e9;
  for (const sim::SceneBox& b : scene.boxes)
    nearest = std::min(nearest, (at - sim::top_face_centre(b.box)).norm());
  EXPECT_LT(nearest, 5.0);
}

// Pallet 190 of `eval-cell --mode sweep3d --seed 101` after its first four picks: a carton tilted
// 7 deg high in the pile, refused only because two touching trays could make its top, is returned
// unverified for the joint probe. Those boxes skipped the grasp pose refinement of the verified
// ones: at main 2cc876b its grasp lay 7.1-8.6 mm off on 8 of 12 sweep noise seeds (7.19 mm for
// this one). Every pick of the rest of the pallet within 5 mm.
TEST(SweepDetector, BoxesLeftToTheJointProbeGetTheGraspRefinementToo) {
  sim::Scene scene = sim::random_pallet(sim::PalletMode::sweep3d, 190);
  ASSERT_EQ(scene.boxes.size(), 8u);
  for (int lifted : {7, 6, 5, 4}) scene.boxes.erase(scene.boxes.begin() + lifted);
  const CellConfig c =
      sim::fit_cell_to_scene(CellConfig::paper_setup(), scene, sim::PalletMode::sweep3d);
  sim::SimCell cell(c, scene, sim::CellTruth::from(c), 193);
  Sweep3dFlow flow(c, {}, cell.robot, cell.gripper, cell.sweep_scanner,
                   make_sweep_detector(sim::SceneGenConfig::default_models()));
  const auto r = sim::unload(flow, flow.log(), c, cell.robot, cell.gripper, cell.scene);
  EXPECT_TRUE(r.pallet_empty);
  EXPECT_EQ(r.failed, 0);
  int probed = 0;
  for (const auto& st : flow.log().steps())
    probed += st.kind == StepKind::kChoice &&
              st.detail.find("the joint probe ruled out") != std::string::npos;
  EXPECT_GE(probed, 1);
  for (const auto& p : r.picks) EXPECT_LT(p.grasp_offset_mm, 5.0) << p.box.value_or(-1);
}

TEST(SweepDetector, RefusesNoModels) {
  EXPECT_THROW(make_sweep_detector({}), std::invalid_argument);
}

// The 2D adapter on the cell's own LMS200 scan: the corners of a lone box, where the ground truth
// has them (robust method: a few mm with 10 mm quantisation and 5 mm noise).
TEST(LayerDetector, FindsTheBoxCornersOfTheCellsScan) {
  sim::Scene scene;
  sim::SceneBox b;
  b.box.size_mm = Vec3(420, 270, 160);
  b.box.T_world_box = make_pose(Vec3(-120, -60, 80), Quat(Eigen::AngleAxisd(0.15, Vec3::UnitZ())));
  scene.boxes.push_back(b);
  const CellConfig c = CellConfig::paper_setup();
  sim::SimCell cell(c, scene, sim::CellTruth::from(c));
  Iso3 T_pallet_sensor = Iso3::Identity();
  T_pallet_sensor.linear() = rot_z(deg2rad(45.0));
  T_pallet_sensor.translation() = Vec3(-760, -510, 80);
  ASSERT_TRUE(
      cell.robot.move_linear(c.T_base_pallet * T_pallet_sensor * c.T_tool_sensor.inverse()).ok);
  const auto truth = sim::oracle_layer_detector(cell.scene, cell.line_scanner)(PolarScan{}).corners;
  ASSERT_EQ(truth.size(), 1u);
  LayerDetector detect = make_layer_detector();
  for (int k = 0; k < 3; ++k) {  // the detector's buffers are reused between scans
    const LayerDetection d = detect(cell.line_scanner.scan());
    const auto& corners = d.corners;
    ASSERT_EQ(corners.size(), 1u);
    ASSERT_EQ(d.faces.size(), 2u);  // the two faces of the box, square to its sides
    EXPECT_NEAR(std::abs((d.faces[0].end - d.faces[0].start)
                             .normalized()
                             .dot((d.faces[1].end - d.faces[1].start).normalized())),
                0.0, 0.03);
    EXPECT_LT((corners[0].position - truth[0].position).norm(), 6.0);
    for (const double side : corners[0].side_rad) {
      double best = kPi;
      for (const double t : truth[0].side_rad)
        best = std::min(best, std::abs(std::remainder(side - t, 2.0 * kPi)));
      EXPECT_LT(rad2deg(best), 1.5);
    }
  }
}

}  // namespace
}  // namespace depal::cell
