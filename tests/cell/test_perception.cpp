#include <gtest/gtest.h>

#include "depal/cell/perception.hpp"
#include "depal/geometry/pose.hpp"
#include "depal/sim/scenes3d.hpp"
#include "depal/sim/sim_cell.hpp"

namespace depal::cell {
namespace {

TEST(SweepDetector, FindsASingleBoxAtItsPoseInTheCellsSweep) {
  const auto models = sim::SceneGenConfig::default_models();
  sim::Scene scene;
  sim::SceneBox b;
  // The tray: a lone carton's top (400 x 300) could also be two touching trays whose joint the
  // parallel-ray default cannot rule out, so the detector refuses it by design (docs/detect3d.md).
  b.box.size_mm = models[1].size_mm;
  b.box.T_world_box = make_pose(Vec3(60, -40, 0.5 * b.box.size_mm.z()),
                                Quat(Eigen::AngleAxisd(0.4, Vec3::UnitZ())));
  b.model = models[1].name;
  scene.boxes.push_back(b);
  const CellConfig c = CellConfig::paper_setup();
  sim::SimCell cell(c, scene, sim::CellTruth::from(c));
  Sweep3dFlow flow(c, {}, cell.robot, cell.sweep_scanner, make_sweep_detector(models));
  const NextPick n = flow.next_pick();
  ASSERT_TRUE(std::holds_alternative<Grasp>(n));
  const Iso3 T = c.T_base_pallet.inverse() * std::get<Grasp>(n).T_base_tool;
  EXPECT_LT((T.translation() - Vec3(60, -40, b.box.size_mm.z())).norm(), 5.0);
  EXPECT_THROW(make_sweep_detector({}), std::invalid_argument);
}

}  // namespace
}  // namespace depal::cell
