#include <gtest/gtest.h>

#include <algorithm>
#include <stdexcept>

#include "depal/algorithms/box_refine.hpp"
#include "depal/algorithms/detect3d.hpp"
#include "depal/geometry/pose.hpp"
#include "depal/sim/eval3d.hpp"
#include "depal/sim/scenario3d.hpp"
#include "depal/sim/sweep.hpp"

namespace depal::algo {
namespace {

// The default sweep (LMS 1.5 m above the pallet, 10 mm between scan lines) over some boxes; the
// image window of box 0's pixels (as the verification would give it).
struct Sweep {
  sim::Scene scene;
  OrganizedCloud cloud;
  SensorRays rays;
  int row_min = 0, row_max = -1, col_min = 0, col_max = -1;
};

// clean: the LMS model without range error and quantisation (its footprint and mixed pixels
// stay).
Sweep sweep_of(const std::vector<sim::SceneBox>& boxes, bool clean) {
  Sweep s;
  s.scene.pallet.size_mm = Vec2(1500, 700);
  s.scene.boxes = boxes;
  sim::SweepConfig sc;
  if (clean) sc.lms.random_error_mm = 0.0, sc.lms.resolution_mm = 0.0;
  sc.lms.seed = 5;
  s.cloud = sim::SweepSensor(sc).scan(s.scene).cloud;
  s.rays = SensorRays::swept(sc.start_world, sc.direction_world);
  s.row_min = s.cloud.height, s.col_min = s.cloud.width;
  for (int r = 0; r < s.cloud.height; ++r)
    for (int c = 0; c < s.cloud.width; ++c)
      if (s.cloud.label[static_cast<size_t>(r * s.cloud.width + c)] == 1) {
        s.row_min = std::min(s.row_min, r), s.row_max = std::max(s.row_max, r);
        s.col_min = std::min(s.col_min, c), s.col_max = std::max(s.col_max, c);
      }
  return s;
}

sim::SceneBox box(const Vec3& size, const Vec3& centre, double yaw_deg) {
  sim::SceneBox b;
  b.box.size_mm = size;
  b.box.T_world_box = make_pose(centre, Quat(Eigen::AngleAxisd(deg2rad(yaw_deg), Vec3::UnitZ())));
  return b;
}

const Vec3 kTray(300, 200, 120), kCarton(400, 300, 180);

// `b` moved by (du, dv) along its own x, y and turned by yaw_deg about z.
OrientedBox perturbed(const OrientedBox& b, double du, double dv, double yaw_deg) {
  OrientedBox p = b;
  const Mat3 R = b.T_world_box.linear();
  p.T_world_box.translation() += du * R.col(0) + dv * R.col(1);
  p.T_world_box.linear() = Eigen::AngleAxisd(deg2rad(yaw_deg), Vec3::UnitZ()) * R;
  return p;
}

double grasp_error_mm(const OrientedBox& a, const OrientedBox& b) {
  return (face_frame(a, grasp_face_of(a)).centre - face_frame(b, grasp_face_of(b)).centre).norm();
}

double yaw_error_deg(const OrientedBox& a, const OrientedBox& b) {
  const Vec3 xa = a.T_world_box.linear().col(0), xb = b.T_world_box.linear().col(0);
  return rad2deg(std::acos(std::min(1.0, std::abs(xa.dot(xb)))));
}

BoxRefinement refine(const Sweep& s, const BoxRefineConfig& config, OrientedBox& b) {
  return refine_verified_box(s.cloud, s.rays, s.row_min, s.row_max, s.col_min, s.col_max, config,
                             b);
}

// Several poses (yaws from nearly axis-aligned, where the scan lines' staircase hides the yaw,
// to diagonal) of a tray, the vertex hypothesis 3.5 mm and 2 deg off.
const std::vector<std::pair<Vec3, double>> kPoses{
    {Vec3(-210, 20, 60), 0.7}, {Vec3(120, -60, 60), 25.0}, {Vec3(330, 90, 60), -58.0}};

TEST(BoxRefine, APerturbedPoseReturnsToTheTruthOnACleanSweep) {
  for (const auto& [centre, yaw] : kPoses) {
    const Sweep s = sweep_of({box(kTray, centre, yaw)}, true);
    const OrientedBox truth = s.scene.boxes[0].box;
    OrientedBox b = perturbed(truth, 2.5, -2.5, 2.0);
    BoxRefineConfig config = Detect3dConfig::sweep().refinement;
    config.max_shift_mm = 8.0;  // the position too
    const BoxRefinement r = refine(s, config, b);
    ASSERT_TRUE(r.applied && r.in_plane) << r.reason;
    EXPECT_EQ(r.sides_seen, 15);
    EXPECT_TRUE(r.yaw_measured);
    EXPECT_LE(r.violations_after, r.violations_before);
    EXPECT_LT(grasp_error_mm(b, truth), 1.0) << "yaw " << yaw;
    EXPECT_LT(yaw_error_deg(b, truth), 0.3) << "yaw " << yaw;
  }
}

TEST(BoxRefine, APerturbedPoseReturnsWithinTheBarsWithLmsNoise) {
  for (const auto& [centre, yaw] : kPoses) {
    const Sweep s = sweep_of({box(kTray, centre, yaw)}, false);
    const OrientedBox truth = s.scene.boxes[0].box;
    OrientedBox b = perturbed(truth, 2.5, -2.5, 2.0);
    BoxRefineConfig config = Detect3dConfig::sweep().refinement;  // the LMS footprint
    config.max_shift_mm = 8.0;                                    // the position too
    const BoxRefinement r = refine(s, config, b);
    ASSERT_TRUE(r.applied && r.in_plane) << r.reason;
    EXPECT_GT(r.edge_points, 20);  // mixed pixels at the sides along the sweep
    EXPECT_LT(grasp_error_mm(b, truth), 5.0) << "yaw " << yaw;
    EXPECT_LT(yaw_error_deg(b, truth), 1.0) << "yaw " << yaw;
    EXPECT_GT(r.plane_points, 500);
    EXPECT_NEAR(r.plane_rms_mm, 4.5, 1.0);  // the LMS's 5 mm range error along tilted rays
  }
}

// A tray between two taller cartons flush against its short sides (1 mm gaps): those sides
// show no drop, only a riser. Its position along them must not move; across them it does.
TEST(BoxRefine, ASideNotSeenDoesNotMove) {
  const Sweep s = sweep_of({box(kTray, Vec3(0, 0, 60), 0.0), box(kCarton, Vec3(351, 0, 90), 0.0),
                            box(kCarton, Vec3(-351, 0, 90), 0.0)},
                           false);
  const OrientedBox truth = s.scene.boxes[0].box;
  OrientedBox b = perturbed(truth, 3.0, 2.0, 0.0);
  const OrientedBox verified = b;
  BoxRefineConfig config = Detect3dConfig::sweep().refinement;
  config.max_shift_mm = 8.0;
  const BoxRefinement r = refine(s, config, b);
  ASSERT_TRUE(r.applied && r.in_plane) << r.reason;
  EXPECT_EQ(r.sides_seen, 12) << "only the long sides (-v, +v) are seen";
  EXPECT_EQ(r.outside_samples[0] + r.outside_samples[1], 0);
  // Along u (the unseen sides' axis) the grasp face centre stays where it was.
  const FaceFrame fv = face_frame(verified, 5), fb = face_frame(b, 5);
  EXPECT_NEAR((fb.centre - fv.centre).dot(fv.u), 0.0, 1e-9);
  EXPECT_NEAR(r.shift_uv_mm.x(), 0.0, 1e-9);
  // Across the seen sides it returns to the truth.
  EXPECT_NEAR((fb.centre - face_frame(truth, 5).centre).dot(fv.v), 0.0, 1.5);
}

// Along the sweep a side across it is seen only at the scan lines (x = -750 + 10 k): between
// the last line on the face and the first one off it. The model's length is a multiple of the
// line spacing, so both ends fix the same 10 mm interval and its middle is within 5 mm of the
// truth whatever the phase: at a line (the worst case: the truth at the interval's end), just
// after one, and half way. Across the sweep the mixed pixels fix the sides within ~1 mm.
TEST(BoxRefine, AlongTheSweepTheEndsFixTheBoxBetweenTwoScanLines) {
  for (const double phase : {0.0, 0.2, 5.0, 9.8}) {
    for (const double yaw : {0.0, 0.4, 90.3}) {
      const Vec3 centre(10.0 + phase, 20.0, 90.0);
      const Sweep s = sweep_of({box(kCarton, centre, yaw)}, false);
      const OrientedBox truth = s.scene.boxes[0].box;
      OrientedBox b = perturbed(truth, 3.0, -2.0, 1.0);
      const BoxRefinement r = refine(s, Detect3dConfig::sweep().refinement, b);
      ASSERT_TRUE(r.applied && r.in_plane) << r.reason;
      EXPECT_FALSE(r.position_kept);
      const Vec3 d = face_frame(b, 5).centre - face_frame(truth, 5).centre;
      EXPECT_LE(std::abs(d.x()), 5.0) << "phase " << phase << " yaw " << yaw;
      EXPECT_LE(std::abs(d.y()), 1.0) << "phase " << phase << " yaw " << yaw;
      EXPECT_LT(yaw_error_deg(b, truth), 0.5) << "phase " << phase << " yaw " << yaw;
    }
  }
}

// Neat layers: a neighbour level with the box across a gap that no scan line meets (here 6 mm,
// between two lines) lies on the line next to the box's last one, 4-connected to its face; and
// the layer below, seen on the line past a box's end, is a surface, not a mixed pixel (a swept
// LMS beam spreads within its scan plane only). Neither may pull the box along the sweep: the
// ends seen fix it within the 10 mm between two lines, the neighbour's end is not the box's.
TEST(BoxRefine, ALevelNeighbourOnTheNextScanLineIsNotTheFace) {
  // Tray ends at x = -97 and 203 (lines at -100, -90, ..., 200, 210); the neighbour from 209.
  const Sweep s = sweep_of({box(kTray, Vec3(53, 0, 240), 0.7), box(kTray, Vec3(359, 0, 240), -0.6),
                            box(kCarton, Vec3(100, 0, 90), 0.0)},
                           false);
  const OrientedBox truth = s.scene.boxes[0].box;
  for (const double du : {-3.0, 3.0}) {
    OrientedBox b = perturbed(truth, du, 1.5, -0.8);
    const BoxRefinement r = refine(s, Detect3dConfig::sweep().refinement, b);
    ASSERT_TRUE(r.applied && r.in_plane) << r.reason;
    const Vec3 d = face_frame(b, 5).centre - face_frame(truth, 5).centre;
    EXPECT_LE(std::abs(d.x()), 5.0) << du;
    EXPECT_LE(std::abs(d.y()), 1.0) << du;
    EXPECT_LT(yaw_error_deg(b, truth), 1.0) << du;
  }
}

// A tray tilted by 4.7 deg, its verified pose 6.5 mm off along the sweep (as eval3d jumbled seed
// 30 before the refined position was applied): the tilted face's ends fix it within the bars.
TEST(BoxRefine, ATiltedTrayOffAlongTheSweepReturns) {
  sim::SceneBox tray = box(kTray, Vec3(90, 108, 390), 89.9);
  tray.box.T_world_box.linear() =
      Eigen::AngleAxisd(deg2rad(4.7), Vec3(-0.65, 0.76, 0.0).normalized()).toRotationMatrix() *
      tray.box.T_world_box.linear();
  const Sweep s = sweep_of({tray}, false);
  const OrientedBox truth = s.scene.boxes[0].box;
  for (const double dx : {-6.5, 6.5}) {
    OrientedBox b = truth;
    b.T_world_box.translation().x() += dx;
    const BoxRefinement r = refine(s, Detect3dConfig::sweep().refinement, b);
    ASSERT_TRUE(r.applied && r.in_plane) << r.reason;
    EXPECT_GT(r.edge_points, 0);  // the sweep preset takes edge points up to 5 deg of tilt
    EXPECT_LT(grasp_error_mm(b, truth), 5.0) << dx;
    EXPECT_LT(yaw_error_deg(b, truth), 1.0) << dx;
  }
}

// A tray standing on its long side (grasp face 300 x 120, 200 mm high) nearly along the sweep,
// 270 mm beside it (eval3d jumbled seed 23): the rays reach its side nearer the sensor from
// outside, so its own side face is in view below that edge. A beam straddling the edge returns
// a range between the face and that side face, not the surface beyond: the range overstates
// its fraction on the face and put "edge points" 2-6 mm beyond the side, which no rectangle of
// the model's size could fit (the verified pose, 1.3 deg off, was kept).
TEST(BoxRefine, ASideFaceInViewGivesNoEdgePointsBeyondTheSide) {
  for (const double y : {269.0, -269.0}) {
    sim::SceneBox tray = box(kTray, Vec3(21, y, 100), 2.6);
    tray.box.T_world_box.linear() =
        tray.box.T_world_box.linear() * Eigen::AngleAxisd(kPi / 2, Vec3::UnitX());
    const Sweep s = sweep_of({tray}, false);
    const OrientedBox truth = s.scene.boxes[0].box;
    ASSERT_NEAR(face_frame(truth, grasp_face_of(truth)).centre.z(), 200.0, 1e-6);
    OrientedBox b = truth;
    b.T_world_box.translation() += Vec3(2.0, -2.5, 0.0);
    // As verified there: 1.3 deg of yaw, the face plane tilted 0.7 deg toward the sensor.
    b.T_world_box.linear() = Eigen::AngleAxisd(deg2rad(0.7), Vec3::UnitX()) *
                             Eigen::AngleAxisd(deg2rad(1.3), Vec3::UnitZ()) *
                             b.T_world_box.linear();
    const BoxRefinement r = refine(s, Detect3dConfig::sweep().refinement, b);
    ASSERT_TRUE(r.applied && r.in_plane) << r.reason;
    EXPECT_TRUE(r.yaw_measured);
    EXPECT_GT(r.edge_points, 10) << "the side away from the sensor still gives edge points";
    EXPECT_LT(grasp_error_mm(b, truth), 5.0) << y;
    EXPECT_LT(yaw_error_deg(b, truth), 0.6) << y;
  }
}

double normal_error_deg(const OrientedBox& a, const OrientedBox& b) {
  const Vec3 na = face_frame(a, grasp_face_of(a)).normal,
             nb = face_frame(b, grasp_face_of(b)).normal;
  return rad2deg(std::acos(std::min(1.0, na.dot(nb))));
}

// A tray standing on its long side: its 120 mm wide grasp face alone fixes its tilt across to
// ~0.45 deg (1 sigma) in the LMS noise (eval3d jumbled seed 7003: 1.57 deg). Its 300 x 200 side
// face toward the sensor is seen by rays 3-6 deg off it, whose range error moves the points
// little across it: fitted with the grasp face as one rotation, the normal is fixed by the side.
// The verified pose here is tilted 1.5 deg across the face (0.3 deg along it), 2 mm off.
TEST(BoxRefine, ATrayOnItsSideGetsItsNormalFromTheSideFaceInView) {
  const BoxRefineConfig config = Detect3dConfig::sweep().refinement;
  ASSERT_TRUE(config.side_planes);
  BoxRefineConfig face_only = config;
  face_only.side_planes = false;
  face_only.max_normal_sigma_deg = 0.0;  // (needs the side planes)
  for (const auto& [y, yaw] : {std::pair{200.0, 0.0}, {-230.0, 20.0}, {260.0, -35.0}}) {
    sim::SceneBox tray = box(kTray, Vec3(-60, y, 100), yaw);
    tray.box.T_world_box.linear() =
        tray.box.T_world_box.linear() * Eigen::AngleAxisd(kPi / 2, Vec3::UnitX());
    const Sweep s = sweep_of({tray}, false);
    const OrientedBox truth = s.scene.boxes[0].box;
    const Mat3 R = truth.T_world_box.linear();
    OrientedBox start = truth;
    start.T_world_box.translation() += Vec3(1.5, -1.0, 0.5);
    // Box x: the 300 mm axis (across the face: its tilt about x).
    start.T_world_box.linear() =
        Eigen::AngleAxisd(deg2rad(1.5), R.col(0)) * Eigen::AngleAxisd(deg2rad(0.3), R.col(1)) * R;
    OrientedBox b = start, alone = start;
    const BoxRefinement r = refine(s, config, b);
    ASSERT_TRUE(r.applied) << r.reason;
    EXPECT_TRUE(r.side_planes_applied) << r.side_planes_reason;
    // The side toward the sensor: box +z (face +v) at y > 0, -z (-v) at y < 0.
    const size_t toward = y > 0 ? 3 : 2;
    EXPECT_GE(r.side_points[toward], config.min_side_points) << y;
    EXPECT_EQ(r.side_points[5 - toward], 0) << "faces away from the sensor";
    EXPECT_LT(normal_error_deg(b, truth), 0.3) << y;
    EXPECT_LT(grasp_error_mm(b, truth), 5.0) << y;
    // Without the side the tilt stays (the face's own points are not fitted again).
    refine(s, face_only, alone);
    EXPECT_GT(normal_error_deg(alone, truth), 1.4) << y;
  }
}

// A 250 x 180 x 100 mm box on its side (eval3d --models D.json jumbled seeds 12, 15: normals 1.37
// and 1.12 deg off): its 250 x 100 mm grasp face alone fixes its tilt across the 100 mm only to
// ~0.5 deg (1 sigma) in the LMS noise, and under the scanner no ray sees its side faces. The
// refinement measures that standard error and refuses the box (its pose unchanged); a carton's
// 400 x 300 mm top, and the same box lying flat (250 x 180), are fixed far better and kept.
TEST(BoxRefine, ANormalThatTheDataDoNotFixIsRefused) {
  const BoxRefineConfig config = Detect3dConfig::sweep().refinement;
  ASSERT_GT(config.max_normal_sigma_deg, 0.0);
  const Vec3 small(250, 180, 100);
  for (const double yaw : {0.0, 30.0, 123.0}) {
    sim::SceneBox on_side = box(small, Vec3(40, 0, 90), yaw);
    on_side.box.T_world_box.linear() =
        on_side.box.T_world_box.linear() * Eigen::AngleAxisd(kPi / 2, Vec3::UnitX());
    const Sweep s = sweep_of({on_side}, false);
    OrientedBox b = s.scene.boxes[0].box;
    const OrientedBox start = b;
    const BoxRefinement r = refine(s, config, b);
    EXPECT_FALSE(r.side_planes_applied) << yaw << ": no side face in view";
    EXPECT_GT(r.normal_sigma_rad, deg2rad(config.max_normal_sigma_deg)) << yaw;
    EXPECT_LT(r.normal_sigma_rad, deg2rad(0.8)) << yaw;
    EXPECT_TRUE(r.normal_not_fixed) << yaw;
    EXPECT_FALSE(r.applied) << yaw;
    EXPECT_EQ(b.T_world_box.matrix(), start.T_world_box.matrix()) << yaw;
  }
  for (const Vec3& size : {kCarton, small}) {
    const Sweep s = sweep_of({box(size, Vec3(40, 0, size.z() / 2), 30.0)}, false);
    OrientedBox b = s.scene.boxes[0].box;
    const BoxRefinement r = refine(s, config, b);
    EXPECT_FALSE(r.normal_not_fixed) << size.transpose();
    EXPECT_GT(r.normal_sigma_rad, 0.0) << size.transpose();
    EXPECT_LT(r.normal_sigma_rad, deg2rad(size.x() > 300 ? 0.15 : 0.3)) << size.transpose();
    EXPECT_TRUE(r.applied) << r.reason;
  }
}

// The same tray with a level tray 3 mm in front of its side toward the sensor: the side is seen
// only above the neighbour's top (80 mm), and the neighbour's top next to the side's plane lies
// within the first pass's tolerance of it. The normal either comes from the side seen above the
// neighbour, or stays; never from the neighbour.
TEST(BoxRefine, ANeighbourInFrontOfASideIsNotFittedAsThatSide) {
  const BoxRefineConfig config = Detect3dConfig::sweep().refinement;
  for (const double yaw : {0.0, 15.0}) {
    sim::SceneBox tray = box(kTray, Vec3(0, 200, 100), yaw);
    tray.box.T_world_box.linear() =
        tray.box.T_world_box.linear() * Eigen::AngleAxisd(kPi / 2, Vec3::UnitX());
    const Vec3 toward = tray.box.T_world_box.linear().col(2);  // box +z: its side toward y = 0
    const sim::SceneBox low = box(kTray, Vec3(0, 200, 60) + (60 + 3 + 100) * toward, yaw);
    const Sweep s = sweep_of({tray, low}, false);
    const OrientedBox truth = s.scene.boxes[0].box;
    const Mat3 R = truth.T_world_box.linear();
    OrientedBox b = truth;
    b.T_world_box.linear() = Eigen::AngleAxisd(deg2rad(1.5), R.col(0)) * R;
    const BoxRefinement r = refine(s, config, b);
    ASSERT_TRUE(r.applied) << r.reason;
    if (r.side_planes_applied)
      EXPECT_LT(normal_error_deg(b, truth), 0.3) << yaw;
    else
      EXPECT_NEAR(normal_error_deg(b, truth), 1.5, 0.01) << yaw << ": " << r.side_planes_reason;
  }
}

// eval3d jumbled seed 5053: a tray tilted 2.7 deg, its side toward the sensor's nadir seen at
// grazing incidence, a box 190 mm taller just beyond that side. Three beams at the side's end of
// their scan lines straddle the edge: sub-rays on the face, on the tray's own side face 16-100
// mm below and on the taller box; their mean range comes out level with the face while their
// rays pass 2 mm beyond the side. Taken as the face reaching there, they excluded the true yaw
// (the verified pose and the truth itself were refined to 1.2 deg of yaw); only their
// footprints' inner ends are known to be on the face.
TEST(BoxRefine, ABeamBesideAHigherBoxIsNotTakenAsTheFaceBeyondTheSide) {
  const sim::Scenario3d s =
      sim::simulate_scenario(sim::SceneKind::jumbled, sim::SensorKind::sweep, 5053);
  const ModelDatabase db = build_model_database(s.models);
  Detect3dConfig config = sim::detection_config_for(s);
  config.refine = false;
  const Detect3dResult r = detect_boxes(s.cloud, db, config);
  const SensorRays rays = config.rays_cloud.transformed(r.T_detect_cloud);
  const sim::BoxTruth& truth = s.truth.at(2);
  ASSERT_LT((truth.box.centre() - Vec3(443, -186, 66)).norm(), 1.0) << "not the scene measured";
  auto in_detection = [&](OrientedBox b) {
    b.T_world_box = r.T_detect_cloud * b.T_world_box;
    return b;
  };
  const OrientedBox truth_detect = in_detection(truth.box);
  int found = 0;
  for (const DetectedBox& d : r.boxes) {
    if ((d.box.centre() - truth.box.centre()).norm() > 20.0) continue;
    ++found;
    // From the verified pose (as detect_boxes refines it) and from the truth itself.
    for (const OrientedBox& start : {in_detection(d.box), truth_detect}) {
      OrientedBox b = start;
      const BoxRefinement ref =
          refine_verified_box(r.cloud_detect, rays, d.row_min, d.row_max, d.col_min, d.col_max,
                              config.refinement, b, &s.cloud, r.T_detect_cloud.linear());
      ASSERT_TRUE(ref.applied && ref.in_plane) << ref.reason;
      EXPECT_LT(grasp_error_mm(b, truth_detect), 5.0);
      EXPECT_LT(yaw_error_deg(b, truth_detect), 1.0);  // was 1.17 and 1.22
    }
  }
  EXPECT_EQ(found, 1);
}

// eval3d --models A.json jumbled seed 6: a 320 x 240 x 150 box on its side, tilted 4 deg, its 320
// mm sides within 2 deg of the scan lines: each lies between the same two scan lines over its
// whole length, so those sides leave 3.6 deg of yaw open, and the 150 mm sides' bounds another
// ~4 deg. The feasible region's centroid was 1.2 deg off (refined from the truth itself too).
// The edge points along the short sides (located to a fraction of a footprint) fix the yaw:
// one least-squares direction through them.
TEST(BoxRefine, EdgePointsFixTheYawWhereTheFeasibleRegionIsWide) {
  sim::Scenario3dConfig sc;
  sc.scene.models = {{"big", Vec3(500, 350, 250)}, {"small", Vec3(320, 240, 150)}};
  const sim::Scenario3d s =
      sim::simulate_scenario(sim::SceneKind::jumbled, sim::SensorKind::sweep, 6, sc);
  const ModelDatabase db = build_model_database(s.models);
  Detect3dConfig config = sim::detection_config_for(s);
  ASSERT_GT(config.refinement.edge_yaw_max_sigma_deg, 0.0);
  config.refine = false;
  const Detect3dResult r = detect_boxes(s.cloud, db, config);
  const SensorRays rays = config.rays_cloud.transformed(r.T_detect_cloud);
  const auto truth = std::find_if(s.truth.begin(), s.truth.end(), [](const sim::BoxTruth& t) {
    return (t.box.centre() - Vec3(598, 59, 132)).norm() < 1.0;
  });
  ASSERT_NE(truth, s.truth.end()) << "not the scene measured";
  auto in_detection = [&](OrientedBox b) {
    b.T_world_box = r.T_detect_cloud * b.T_world_box;
    return b;
  };
  const OrientedBox truth_detect = in_detection(truth->box);
  BoxRefineConfig centroid = config.refinement;
  centroid.edge_yaw_max_sigma_deg = 0.0;
  int found = 0;
  for (const DetectedBox& d : r.boxes) {
    if ((d.box.centre() - truth->box.centre()).norm() > 20.0) continue;
    ++found;
    for (const OrientedBox& start : {in_detection(d.box), truth_detect}) {
      OrientedBox b = start, c = start;
      const BoxRefinement ref =
          refine_verified_box(r.cloud_detect, rays, d.row_min, d.row_max, d.col_min, d.col_max,
                              config.refinement, b, &s.cloud, r.T_detect_cloud.linear());
      ASSERT_TRUE(ref.applied && ref.in_plane) << ref.reason;
      EXPECT_TRUE(ref.edge_yaw);
      EXPECT_LT(yaw_error_deg(b, truth_detect), 0.5);
      EXPECT_LT(grasp_error_mm(b, truth_detect), 2.0);
      refine_verified_box(r.cloud_detect, rays, d.row_min, d.row_max, d.col_min, d.col_max,
                          centroid, c, &s.cloud, r.T_detect_cloud.linear());
      EXPECT_GT(yaw_error_deg(c, truth_detect), 1.0);  // the centroid: 1.21 and 1.16
    }
  }
  EXPECT_EQ(found, 1);
}

// Pruning the samples per yaw window is exact: the same pose and diagnostics, to the bit, as
// every sample at every yaw (noisy sweeps, yaws from axis-aligned to diagonal, two models).
TEST(BoxRefine, PruningTheSamplesPerYawWindowChangesNothing) {
  BoxRefineConfig all;
  all.footprint_half_deg = Detect3dConfig::sweep().refinement.footprint_half_deg;
  all.prune_samples = false;
  BoxRefineConfig pruned = all;
  pruned.prune_samples = true;
  int measured = 0;
  for (const auto& [centre, yaw] : kPoses)
    for (const Vec3& size : {kTray, kCarton}) {
      const Vec3 c(centre.x(), centre.y(), size.z() / 2);
      const Sweep s = sweep_of({box(size, c, yaw)}, false);
      const OrientedBox start = perturbed(s.scene.boxes[0].box, 3.0, -2.0, 1.5);
      OrientedBox a = start, b = start;
      const BoxRefinement ra = refine(s, all, a), rb = refine(s, pruned, b);
      EXPECT_EQ(a.T_world_box.matrix(), b.T_world_box.matrix()) << yaw;
      EXPECT_EQ(ra.yaw_min_rad, rb.yaw_min_rad);
      EXPECT_EQ(ra.yaw_max_rad, rb.yaw_max_rad);
      EXPECT_EQ(ra.violations_after, rb.violations_after);
      EXPECT_EQ(ra.reason, rb.reason);
      measured += ra.yaw_measured;
    }
  EXPECT_GE(measured, 4);  // the fine search ran, not only the coarse one
}

TEST(BoxRefine, TooFewPointsGiveNoRefinementAndSayWhy) {
  const Sweep s = sweep_of({box(kTray, Vec3(0, 0, 60), 10.0)}, false);
  const OrientedBox truth = perturbed(s.scene.boxes[0].box, 3.0, 0.0, 1.0);
  OrientedBox b = truth;
  // A 3 x 3 pixel window, not grown: a handful of face points.
  const int r0 = (s.row_min + s.row_max) / 2, c0 = (s.col_min + s.col_max) / 2;
  BoxRefineConfig tight;
  tight.window_grow_px = 0;
  const BoxRefinement r = refine_verified_box(s.cloud, s.rays, r0, r0 + 2, c0, c0 + 2, tight, b);
  EXPECT_FALSE(r.applied);
  EXPECT_NE(r.reason.find("too few plane points"), std::string::npos) << r.reason;
  EXPECT_EQ(b.T_world_box.matrix(), truth.T_world_box.matrix());
  // An empty window.
  const BoxRefinement e = refine_verified_box(s.cloud, s.rays, 0, -1, 0, -1, {}, b);
  EXPECT_FALSE(e.applied);
  EXPECT_EQ(e.reason, "no image window");
  // A box over empty pallet: no face points at all.
  OrientedBox away = truth;
  away.T_world_box.translation() += Vec3(0, 0, 300);
  const BoxRefinement a = refine(s, {}, away);
  EXPECT_FALSE(a.applied);
  EXPECT_NE(a.reason.find("too few plane points"), std::string::npos) << a.reason;
}

TEST(BoxRefine, ABadConfigIsRefusedByName) {
  BoxRefineConfig c;
  c.trim_fraction = 0.6;
  EXPECT_THROW(c.validate(), std::invalid_argument);
  c = {};
  c.drop_mm = c.face_tolerance_mm;
  EXPECT_THROW(c.validate(), std::invalid_argument);
  c = {};
  c.max_normal_sigma_deg = 0.4;  // measured by the side-plane fit, which is off by default
  EXPECT_THROW(c.validate(), std::invalid_argument);
  c.side_planes = true;
  EXPECT_NO_THROW(c.validate());
  c.max_normal_sigma_deg = -1.0;
  EXPECT_THROW(c.validate(), std::invalid_argument);
  c = {};
  c.edge_yaw_min_points = 2;  // a line per side needs a spread of residuals
  EXPECT_THROW(c.validate(), std::invalid_argument);
  EXPECT_NO_THROW(BoxRefineConfig{}.validate());
}

}  // namespace
}  // namespace depal::algo
