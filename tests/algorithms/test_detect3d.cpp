#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <tuple>

#include "depal/algorithms/detect3d.hpp"
#include "depal/geometry/pose.hpp"
#include "depal/sim/camera3d.hpp"
#include "depal/sim/eval3d.hpp"
#include "depal/sim/scenario3d.hpp"
#include "depal/sim/sweep.hpp"
#include "support/sim_fixtures.hpp"

namespace depal::algo {
namespace {

const std::vector<BoxModel>& models() {
  static const std::vector<BoxModel> m{{"carton", Vec3(400, 300, 180)},
                                       {"tray", Vec3(300, 200, 120)}};
  return m;
}

sim::Scene two_boxes() {
  sim::Scene s;
  s.pallet.size_mm = Vec2(1500, 700);
  sim::SceneBox a;
  a.model = "carton";
  a.box.size_mm = models()[0].size_mm;
  a.box.T_world_box =
      make_pose(Vec3(-300, 40, 90), Quat(Eigen::AngleAxisd(deg2rad(100), Vec3::UnitZ())));
  sim::SceneBox b;
  b.model = "tray";
  b.box.size_mm = models()[1].size_mm;
  b.box.T_world_box =
      make_pose(Vec3(320, -60, 60), Quat(Eigen::AngleAxisd(deg2rad(-35), Vec3::UnitZ())));
  s.boxes = {a, b};
  return s;
}

// The detection settings of the default sweep (its path: x at 1.5 m above the pallet).
Detect3dConfig sweep_config() {
  Detect3dConfig c = Detect3dConfig::sweep();
  const sim::SweepConfig sc;
  c.rays_cloud = SensorRays::swept(sc.start_world, sc.direction_world);
  return c;
}

OrganizedCloud sweep(const sim::Scene& scene) {
  sim::SweepConfig sc;
  sc.lms.seed = 11;
  return sim::SweepSensor(sc).scan(scene).cloud;
}

// The detected box matching `truth` (same model, centre within 20 mm), or nullptr.
const DetectedBox* find(const Detect3dResult& r, const ModelDatabase& db,
                        const sim::SceneBox& truth) {
  for (const DetectedBox& d : r.boxes)
    if (db.models[static_cast<size_t>(d.model)].model.name == truth.model &&
        (d.box.centre() - truth.box.centre()).norm() < 20.0)
      return &d;
  return nullptr;
}

double yaw_error_deg(const OrientedBox& a, const OrientedBox& b) {
  // Top faces of upright boxes: compare the x axes modulo half turns.
  const Vec3 xa = a.T_world_box.linear().col(0), xb = b.T_world_box.linear().col(0);
  return rad2deg(std::acos(std::min(1.0, std::abs(xa.dot(xb)))));
}

sim::SceneBox box_at(int model, const Vec3& centre, double yaw_deg) {
  sim::SceneBox b;
  b.model = models()[static_cast<size_t>(model)].name;
  b.box.size_mm = models()[static_cast<size_t>(model)].size_mm;
  b.box.T_world_box = make_pose(centre, Quat(Eigen::AngleAxisd(deg2rad(yaw_deg), Vec3::UnitZ())));
  return b;
}

TEST(Detect3d, FindsTwoFreeBoxesOnASweepWithGraspAccuracy) {
  const auto scene = two_boxes();
  const auto db = build_model_database(models());
  const auto r = detect_boxes(sweep(scene), db, sweep_config());
  ASSERT_EQ(r.boxes.size(), 2u);
  for (const auto& truth : scene.boxes) {
    const DetectedBox* d = find(r, db, truth);
    ASSERT_NE(d, nullptr) << truth.model;
    const Vec3 grasp_truth = truth.box.centre() + Vec3(0, 0, 0.5 * truth.box.size_mm.z());
    EXPECT_LT((d->grasp_position - grasp_truth).norm(), 5.0) << truth.model;
    EXPECT_LT(rad2deg(std::acos(std::min(1.0, d->grasp_normal.dot(Vec3::UnitZ())))), 1.0);
    EXPECT_LT(yaw_error_deg(d->box, truth.box), 1.0);
    EXPECT_TRUE(d->free);
    // The face regions recognition used come with the result (the cell's second recognition
    // pass reuses them): one on each top face, in the detection frame.
    const Iso3 T_cloud_detect = r.T_detect_cloud.inverse();
    EXPECT_TRUE(std::any_of(r.regions.begin(), r.regions.end(), [&](const FaceRegion& f) {
      return (T_cloud_detect * f.centre - grasp_truth).norm() < 15.0 &&
             (T_cloud_detect.linear() * f.plane.normal).z() > std::cos(deg2rad(2.0));
    })) << truth.model;
  }
  // The carton's top is higher: it is the one pick.
  EXPECT_GE(r.chosen, 0);
  EXPECT_EQ(db.models[static_cast<size_t>(r.boxes[static_cast<size_t>(r.chosen)].model)].model.name,
            "carton");
  EXPECT_GT(r.jump_pixels, 0);
  EXPECT_GE(r.vertices.size(), 4u);
}

TEST(Detect3d, FindsLoneBoxesSeenByTheCameraWithGraspAccuracy) {
  // The simulated Kinect 2 m above the pallet centre. Boxes off the optical axis show the side
  // facing it obliquely or (grazing) not at all, and the side facing away not at all; the
  // carton lies on its side (its 400 x 180 face up).
  const sim::CameraSensor camera{sim::CameraConfig{}};
  Detect3dConfig config = Detect3dConfig::camera();
  config.rays_cloud = SensorRays::central(camera.config().T_world_camera.translation());
  const auto db = build_model_database(models());
  const Mat3 on_side = Eigen::AngleAxisd(deg2rad(90), Vec3::UnitX()).toRotationMatrix();
  const std::vector<std::pair<sim::SceneBox, sim::SceneBox>> layouts{
      {box_at(0, Vec3(-420, 110, 90), 25.0), box_at(1, Vec3(430, -130, 60), -40.0)},
      {box_at(1, Vec3(-560, -150, 60), 70.0), box_at(0, Vec3(150, 80, 150), 10.0)}};
  for (size_t k = 0; k < layouts.size(); ++k) {
    sim::Scene s;
    s.pallet.size_mm = Vec2(1500, 700);
    s.boxes = {layouts[k].first, layouts[k].second};
    if (k == 1) {
      s.boxes[1].box.T_world_box.linear() = s.boxes[1].box.T_world_box.linear() * on_side;
    }
    const auto r = detect_boxes(camera.capture(s).cloud, db, config);
    EXPECT_EQ(r.boxes.size(), 2u) << k;
    for (const sim::SceneBox& truth : s.boxes) {
      const DetectedBox* d = find(r, db, truth);
      ASSERT_NE(d, nullptr) << k << " " << truth.model;
      const OrientedBox& t = truth.box;
      const FaceFrame ff = face_frame(t, grasp_face_of(t));
      EXPECT_LT((d->grasp_position - ff.centre).norm(), 5.0) << k << " " << truth.model;
      EXPECT_LT(rad2deg(std::acos(std::min(1.0, d->grasp_normal.dot(Vec3::UnitZ())))), 1.0);
      const FaceFrame df = face_frame(d->box, d->grasp_face);
      EXPECT_LT(rad2deg(std::acos(std::min(1.0, std::abs(df.u.dot(ff.u))))), 1.0) << k;
      EXPECT_TRUE(d->free);
    }
  }
}

TEST(Detect3d, DetectionIsInvariantToRigidMotionsOfTheCloud) {
  const auto scene = two_boxes();
  const auto db = build_model_database(models());
  const OrganizedCloud cloud = sweep(scene);
  const auto ref = detect_boxes(cloud, db, sweep_config());
  Iso3 T = Iso3::Identity();
  T.linear() = Quat(Eigen::AngleAxisd(0.7, Vec3(0.3, -1.0, 0.4).normalized())).toRotationMatrix();
  T.translation() = Vec3(2500, -800, 300);
  OrganizedCloud moved = cloud;
  for (Vec3& p : moved.points_mm)
    if (OrganizedCloud::valid(p)) p = T * p;
  Detect3dConfig config = sweep_config();
  config.up_cloud = T.linear() * Vec3::UnitZ();
  config.rays_cloud = config.rays_cloud.transformed(T);
  const auto got = detect_boxes(moved, db, config);
  ASSERT_EQ(got.boxes.size(), ref.boxes.size());
  for (size_t i = 0; i < ref.boxes.size(); ++i) {
    EXPECT_LT((got.boxes[i].box.centre() - T * ref.boxes[i].box.centre()).norm(), 0.5);
    EXPECT_LT((got.boxes[i].grasp_normal - T.linear() * ref.boxes[i].grasp_normal).norm(), 1e-4);
  }
}

TEST(Detect3d, RotationAndFilterOnTwoThreadsGiveTheSameFeatures) {
  // A camera cloud whose up is not +z: the rotation is computed, not copied.
  const sim::Scenario3d s =
      sim::simulate_scenario(sim::SceneKind::jumbled, sim::SensorKind::camera, 5);
  const Mat3 R = Quat(Eigen::AngleAxisd(0.4, Vec3(1.0, 0.2, 0.0).normalized())).toRotationMatrix();
  OrganizedCloud tilted = s.cloud;
  for (Vec3& p : tilted.points_mm)
    if (OrganizedCloud::valid(p)) p = R * p;
  Detect3dConfig config = sim::detection_config_for(s);
  config.up_cloud = R * Vec3::UnitZ();
  config.rays_cloud = config.rays_cloud.transformed(Iso3(R));
  config.filter.parallel = true;
  const Detect3dResult a = detect_features(tilted, config);
  config.filter.parallel = false;
  const Detect3dResult b = detect_features(tilted, config);
  EXPECT_GT(a.mixed_removed, 0);
  test::expect_identical_clouds(a.cloud_detect, b.cloud_detect);
  EXPECT_EQ(a.edges.flags, b.edges.flags);
  EXPECT_EQ(a.lines.size(), b.lines.size());
  EXPECT_EQ(a.vertices.size(), b.vertices.size());
}

// What every stage produces on the benchmark scenes (bench/bench_detect.cpp: jumbled, seed 3):
// speed work must leave these exactly as they are. A change that is meant to alter results
// updates the numbers in the same commit and says why (camera: range-dependent edge noise since
// ecd7864; the noise of each run of a profile at its own range, local pairs in the line fit and
// side tests through a box's own side faces since h3dcam's first commit: the floor's noise no
// longer hides the box tops' edges, 2043 -> 2781 jump pixels, 2064 -> 36 crease pixels of
// noise, 2 -> 3 boxes; 4 before the seam rule of ff84499 refused one on this scene; line
// inliers at the noise of the line's range, pieces fitted one by one, 30 mm lines: 2573 -> 2597
// line pixels, 27 -> 26 vertex candidates, 25 -> 26 vertices; 4 -> 5 boxes since rows where
// something in front of a face hides a seam line no longer count as the seam showing: the
// fifth matches a true box).
struct StageCounts {
  int valid, mixed, spikes, isolated;  // range filter
  int lines_scanned, jump, crease;     // range edges
  int components, small_components;    // edge lines
  int lines, line_pixels;              //
  int vertex_candidates, vertices;     // vertices
  int boxes, chosen;                   // recognition, grasp choice
};

StageCounts stage_counts(const Detect3dResult& r) {
  int line_pixels = 0;
  for (const EdgeLine& l : r.lines) line_pixels += l.support;
  return {r.valid_pixels,
          r.mixed_removed,
          r.spikes_removed,
          r.isolated_removed,
          r.lines_scanned,
          r.jump_pixels,
          r.crease_pixels,
          r.components,
          r.small_components,
          static_cast<int>(r.lines.size()),
          line_pixels,
          r.vertex_candidates,
          static_cast<int>(r.vertices.size()),
          static_cast<int>(r.boxes.size()),
          r.chosen};
}

void expect_counts(const StageCounts& got, const StageCounts& want) {
  EXPECT_EQ(got.valid, want.valid);
  EXPECT_EQ(got.mixed, want.mixed);
  EXPECT_EQ(got.spikes, want.spikes);
  EXPECT_EQ(got.isolated, want.isolated);
  EXPECT_EQ(got.lines_scanned, want.lines_scanned);
  EXPECT_EQ(got.jump, want.jump);
  EXPECT_EQ(got.crease, want.crease);
  EXPECT_EQ(got.components, want.components);
  EXPECT_EQ(got.small_components, want.small_components);
  EXPECT_EQ(got.lines, want.lines);
  EXPECT_EQ(got.line_pixels, want.line_pixels);
  EXPECT_EQ(got.vertex_candidates, want.vertex_candidates);
  EXPECT_EQ(got.vertices, want.vertices);
  EXPECT_EQ(got.boxes, want.boxes);
  EXPECT_EQ(got.chosen, want.chosen);
}

Detect3dResult detect_benchmark_scene(sim::SensorKind sensor) {
  const sim::Scenario3d s = sim::simulate_scenario(sim::SceneKind::jumbled, sensor, 3);
  return detect_boxes(s.cloud, build_model_database(s.models), sim::detection_config_for(s));
}

TEST(Detect3d, StageOutputsArePinnedOnTheBenchmarkSweep) {
  expect_counts(stage_counts(detect_benchmark_scene(sim::SensorKind::sweep)),
                {59771, 780, 0, 0, 552, 1197, 78, 221, 176, 29, 692, 7, 7, 5, 0});
}

TEST(Detect3d, StageOutputsArePinnedOnTheBenchmarkCameraCloud) {
  expect_counts(stage_counts(detect_benchmark_scene(sim::SensorKind::camera)),
                {284954, 1515, 18287, 6, 1120, 2781, 36, 68, 43, 46, 2597, 26, 26, 5, 0});
}

TEST(Detect3d, ALoneCartonIsOneBoxNotTwoTouchingTrays) {
  // Its top (400 x 300) could be two trays' tops (200 x 300) side by side, but the pallet lies
  // one carton height (180), not one tray height (120), below it. (Not at x = 120: there its
  // sides would fall exactly on scan lines, 10 mm apart, which leaves the position 5 mm open.)
  const auto db = build_model_database(models());
  for (double yaw : {0.0, 90.0, 27.0}) {
    sim::Scene s;
    s.pallet.size_mm = Vec2(1500, 700);
    s.boxes = {box_at(0, Vec3(123, 40, 90), yaw)};
    const auto r = detect_boxes(sweep(s), db, sweep_config());
    ASSERT_EQ(r.boxes.size(), 1u) << yaw;
    const DetectedBox* d = find(r, db, s.boxes[0]);
    ASSERT_NE(d, nullptr) << yaw;
    EXPECT_LT((d->grasp_position - Vec3(123, 40, 180)).norm(), 5.0) << yaw;
    EXPECT_LT(yaw_error_deg(d->box, s.boxes[0].box), 1.0) << yaw;
    EXPECT_TRUE(d->graspable);
  }
}

TEST(Detect3d, TwoTouchingTraysAreNeverOneCarton) {
  // 0.5 mm apart, the joint across or along the sweep: the pallet lies one tray height below.
  const auto db = build_model_database(models());
  for (bool along : {false, true}) {
    sim::Scene s;
    s.pallet.size_mm = Vec2(1500, 700);
    const Vec3 step = along ? Vec3(0, 100.25, 0) : Vec3(100.25, 0, 0);
    const double yaw = along ? 0.0 : 90.0;
    s.boxes = {box_at(1, Vec3(-50, 20, 60) + step, yaw), box_at(1, Vec3(-50, 20, 60) - step, yaw)};
    const auto r = detect_boxes(sweep(s), db, sweep_config());
    for (const DetectedBox& d : r.boxes) {
      EXPECT_EQ(db.models[static_cast<size_t>(d.model)].model.name, "tray") << along;
      EXPECT_TRUE(find(r, db, s.boxes[0]) == &d || find(r, db, s.boxes[1]) == &d) << along;
    }
    // Their joint face was considered as a carton and refused (by one of the image tests).
    EXPECT_GT(r.recognition.refused, 0) << along;
  }
}

// A lone upright tray recognised from the face regions of `cloud` alone (no vertices), verified
// and refined by the same image tests, with grasp accuracy.
void expect_tray_from_its_face_region_alone(const OrganizedCloud& cloud,
                                            const Detect3dConfig& config,
                                            const sim::SceneBox& tray) {
  const auto db = build_model_database(models());
  const Detect3dResult f = detect_features(cloud, config);
  const FaceRegionResult regions = find_face_regions(f.cloud_detect, f.edges, config.regions);
  const SensorRays rays = config.rays_cloud.transformed(f.T_detect_cloud);
  const RecognitionResult r =
      recognise_boxes(f.cloud_detect, {}, db, rays, config.recognition, regions.regions);
  ASSERT_EQ(r.boxes.size(), 1u);
  const DetectedBox& d = r.boxes[0];
  EXPECT_EQ(db.models[static_cast<size_t>(d.model)].model.name, "tray");
  EXPECT_EQ(d.vertex, -1);
  EXPECT_GT(r.region_hypotheses, 0);
  const Vec3 top = tray.box.T_world_box.translation() + Vec3(0, 0, 0.5 * tray.box.size_mm.z());
  EXPECT_LT((d.grasp_position - top).norm(), 5.0);
  EXPECT_LT(rad2deg(std::acos(std::min(1.0, d.grasp_normal.dot(Vec3::UnitZ())))), 1.0);
  EXPECT_LT(yaw_error_deg(d.box, tray.box), 1.0);
}

TEST(Detect3d, AFaceRegionAloneFindsABoxWithGraspAccuracy) {
  // No vertices at all (as when a face's edges give no lines): the face region of a lone tray
  // gives the hypothesis.
  sim::Scene s;
  s.pallet.size_mm = Vec2(1500, 700);
  s.boxes = {box_at(1, Vec3(-143, 61, 60), 33.0)};
  expect_tray_from_its_face_region_alone(sweep(s), sweep_config(), s.boxes[0]);
}

TEST(Detect3d, AFaceRegionAloneFindsABoxSeenByTheCamera) {
  // The same on the simulated Kinect 2 m above the pallet centre (the camera preset, face
  // regions on, at its range-dependent noise): a tray off the optical axis.
  const sim::CameraSensor camera{sim::CameraConfig{}};
  Detect3dConfig config = Detect3dConfig::camera();
  ASSERT_TRUE(config.face_regions);
  config.rays_cloud = SensorRays::central(camera.config().T_world_camera.translation());
  sim::Scene s;
  s.pallet.size_mm = Vec2(1500, 700);
  s.boxes = {box_at(1, Vec3(-380, 90, 60), 21.0)};
  expect_tray_from_its_face_region_alone(camera.capture(s).cloud, config, s.boxes[0]);
}

TEST(Detect3d, TwoTraysOfOneHeightAGapApartAreBothFoundByTheCamera) {
  // Two trays side by side on the pallet, 7 mm apart, the gap 200 mm off the optical axis of the
  // simulated Kinect 2 m above (1.88 m from the tray tops: ~2 px). Its rays run 6 deg off the
  // gap's walls, beyond the camera's 75 deg incidence limit, and meet a wall 66 mm down, before
  // the pallet 120 mm down: the gap is a band of no-return pixels between two faces at one
  // height, which backs the sides next to it (EvidenceConfig::no_return_incidence_deg). Without
  // it neither tray has all four sides.
  const sim::CameraSensor camera{sim::CameraConfig{}};
  const auto db = build_model_database(models());
  sim::Scene s;
  s.pallet.size_mm = Vec2(1500, 700);
  s.boxes = {box_at(1, Vec3(-353.5, 20, 60), 0.0), box_at(1, Vec3(-46.5, 20, 60), 0.0)};
  const OrganizedCloud cloud = camera.capture(s).cloud;
  Detect3dConfig config = Detect3dConfig::camera();
  config.rays_cloud = SensorRays::central(camera.config().T_world_camera.translation());
  const Detect3dResult r = detect_boxes(cloud, db, config);
  EXPECT_EQ(r.boxes.size(), 2u);
  for (const sim::SceneBox& tray : s.boxes) {
    const DetectedBox* d = find(r, db, tray);
    ASSERT_NE(d, nullptr);
    const Vec3 top = tray.box.T_world_box.translation() + Vec3(0, 0, 60);
    EXPECT_LT((d->grasp_position - top).norm(), 5.0);
  }
  config.recognition.evidence.no_return_incidence_deg = 0.0;
  const Detect3dResult without = detect_boxes(cloud, db, config);
  for (const sim::SceneBox& tray : s.boxes) EXPECT_EQ(find(without, db, tray), nullptr);
}

TEST(Detect3d, ACartonOnAHiddenTrayIsOneBoxWhenItsMiddleIsSeenWhole) {
  // A carton on a tray it hides: the pallet lies 300 mm below (one carton plus one tray, or one
  // tray on a carton), so only the line where two trays would meet can tell, and only where a
  // 1 mm joint there would have shown. Long side 8 deg from x: the line runs 8 deg from the scan
  // lines, 3 of them cross it, each over ~7 mm of its width, seeing down into a joint there: one
  // box. Long side 70 deg from x: every scan line crosses it cleanly, but each ray would reach
  // only ~5 mm into a 1 mm joint there (invisible); along the scan lines (long side along x) no
  // scan line crosses it, and along the sweep (long side along y) the rays 1-2 deg off the
  // vertical reach ~30 mm into it, less than a beam's footprint: refused, with the reason.
  const auto db = build_model_database(models());
  for (double yaw : {8.0, 70.0, 0.0, 90.0}) {
    sim::Scene s;
    s.pallet.size_mm = Vec2(1500, 700);
    s.boxes = {box_at(1, Vec3(37, -21, 60), yaw + 90.0), box_at(0, Vec3(37, -21, 210), yaw)};
    const auto r = detect_boxes(sweep(s), db, sweep_config());
    const DetectedBox* d = find(r, db, s.boxes[1]);
    if (yaw == 8.0) {
      ASSERT_NE(d, nullptr);
      EXPECT_LT((d->grasp_position - Vec3(37, -21, 300)).norm(), 5.0);
      EXPECT_TRUE(d->graspable);
    } else {
      EXPECT_EQ(d, nullptr) << yaw;
      EXPECT_GT(r.recognition.rejections[static_cast<size_t>(Rejection::kAmbiguousTiling)], 0)
          << yaw;
    }
  }
}

TEST(Detect3d, ACleanSeamOutweighsASurfaceOneTrayHeightBelowNearby) {
  // The carton on a hidden tray of the test above (seam 8 deg from the scan lines, crossed
  // cleanly where a joint would have shown), beside a second carton standing on the pallet 40 mm
  // away: its top lies one tray height (120) below the first carton's, where two trays tiling the
  // top could stand. In a pile some surface lies at any height near a box; the scan lines across
  // the seam decide.
  const auto db = build_model_database(models());
  sim::Scene s;
  s.pallet.size_mm = Vec2(1500, 700);
  const Vec3 across(-std::sin(deg2rad(8.0)), std::cos(deg2rad(8.0)), 0.0);
  s.boxes = {box_at(1, Vec3(37, -21, 60), 98.0), box_at(0, Vec3(37, -21, 210), 8.0),
             box_at(0, Vec3(37, -21, 90) + 340.0 * across, 8.0)};
  const auto r = detect_boxes(sweep(s), db, sweep_config());
  const DetectedBox* d = find(r, db, s.boxes[1]);
  ASSERT_NE(d, nullptr);
  EXPECT_LT((d->grasp_position - Vec3(37, -21, 300)).norm(), 5.0);
  EXPECT_TRUE(d->graspable);
  for (const DetectedBox& b : r.boxes)
    EXPECT_TRUE(find(r, db, s.boxes[1]) == &b || find(r, db, s.boxes[2]) == &b);
}

TEST(Detect3d, TwoTouchingTraysOnACartonAreNeverOneCarton) {
  // The worst case for the carton-on-a-tray rule above: two trays 1 mm apart exactly on a
  // carton, the pallet 300 mm below, their joint along the sweep (every scan line crosses it at
  // the same place between two beams: it may stay unseen) or oblique to it (dips in the scan
  // lines where it passes under a beam), at several offsets of the joint between two beams;
  // below the sweep path and 150 mm beside it, where the rays, 5-10 deg off the vertical, reach
  // only a few mm into the joint (before the joint's visibility was predicted, 71 of 108 such
  // poses at 5 deg steps of yaw gave a carton there).
  const auto db = build_model_database(models());
  for (double y : {0.0, 150.0})
    for (double yaw : {90.0, 70.0, 50.0, 125.0})
      for (double off : {0.0, 0.8, 1.6, 2.4}) {
        sim::Scene s;
        s.pallet.size_mm = Vec2(1500, 700);
        const Vec3 c(37, y + off, 90);
        const Vec3 step = 100.5 * Vec3(std::cos(deg2rad(yaw)), std::sin(deg2rad(yaw)), 0.0);
        s.boxes = {box_at(0, c, yaw), box_at(1, c - step + Vec3(0, 0, 150), yaw + 90.0),
                   box_at(1, c + step + Vec3(0, 0, 150), yaw + 90.0)};
        const auto r = detect_boxes(sweep(s), db, sweep_config());
        for (const DetectedBox& d : r.boxes)
          EXPECT_EQ(db.models[static_cast<size_t>(d.model)].model.name, "tray")
              << y << " " << yaw << " " << off;
      }
}

// In the jumbled sweep scene of eval3d seed `seed`: every detected box is a true one (same model,
// centre within 20 mm), and the true box centred at `centre` (within 5 mm) is among them, its
// grasp within 5 mm.
void expect_jumbled_box_found(int seed, const Vec3& centre) {
  const sim::Scenario3d s =
      sim::simulate_scenario(sim::SceneKind::jumbled, sim::SensorKind::sweep, seed);
  const auto db = build_model_database(s.models);
  const auto r = detect_boxes(s.cloud, db, sim::detection_config_for(s));
  bool found = false;
  for (const DetectedBox& d : r.boxes) {
    const std::string& name = db.models[static_cast<size_t>(d.model)].model.name;
    const sim::BoxTruth* match = nullptr;
    for (const sim::BoxTruth& t : s.truth)
      if (t.model == name && (t.box.centre() - d.box.centre()).norm() < 20.0) match = &t;
    ASSERT_NE(match, nullptr) << seed << " " << d.box.centre().transpose();
    if ((match->box.centre() - centre).norm() > 5.0) continue;
    found = true;
    EXPECT_LT((d.grasp_position - match->grasp_position_world).norm(), 5.0) << seed;
  }
  EXPECT_TRUE(found) << seed;
}

TEST(Detect3d, ATiltedCartonWhoseWallEndsAboveWhereAFlushBoxWouldIsOneBox) {
  // eval3d jumbled sweep seeds 4 and 11: a carton tilted 8 deg on hidden boxes, its top 500 mm
  // up; the surfaces around it lie neither one carton nor one tray height below, no scan line
  // would show a joint on its seam line. The wall on its high side faces up: seen down to
  // 140-176 mm and past it before 240 mm, where two trays (120 mm) making its top would need a
  // flush box shorter than any model under them. Refused at main d02b8e8
  // (may_be_touching_boxes); now found, with grasp accuracy, and no false box in those scenes.
  // Seed 20: a carton tilted 6 deg on a tray, its wall seen to 142-148 mm and past it at
  // 220-239 mm on 2 bins only (refused at main caf32ce, 3 bins needed).
  expect_jumbled_box_found(4, Vec3(-172, 39, 407));
  expect_jumbled_box_found(11, Vec3(-209, 66, 417));
  expect_jumbled_box_found(20, Vec3(465, 103, 346));
}

TEST(Detect3d, ATiltedCartonStandsOnASurfaceSeenDeeperBesideItsHigherSides) {
  // eval3d jumbled sweep seeds 48 and 50: cartons tilted 4 deg, resting on the corner of a
  // level box whose top shows beside them 190-220 mm below the tilted top (its plane rises away
  // from where the carton touches), nothing one tray height (120) below, no joint visible and no
  // wall deep enough. Refused at main dc43da7 (no surface within 15 mm of 180 mm below the
  // face); a box tilted by theta stands on a level surface between its lowest corner's height
  // and the height under its face nearest the surface (divided by cos theta): found now.
  expect_jumbled_box_found(48, Vec3(398, 56, 461));
  expect_jumbled_box_found(50, Vec3(220, -46, 287));
  expect_jumbled_box_found(50, Vec3(-511, 70, 284));
}

TEST(Detect3d, TwoTraysTiltedTogetherOnALevelBoxAreNeverOneCarton) {
  // Two trays 1 mm apart tilted together (4-8 deg), their tops a carton's 400 x 300, their low
  // edge on a carton lying flat whose top shows beyond their high side, 120-160 mm below their
  // tilted top there: the surface that two trays stand on, at the carton's 180 mm only beside the
  // higher parts of the face. Never one carton, below the sweep path and beside it.
  const auto db = build_model_database(models());
  for (double tilt : {4.0, 6.0, 8.0})
    for (double yaw : {0.0, 35.0})
      for (double y : {0.0, -200.0}) {
        const double t = deg2rad(tilt);
        const Quat q(Eigen::AngleAxisd(deg2rad(yaw), Vec3::UnitZ()) *
                     Eigen::AngleAxisd(t, Vec3::UnitX()));
        const Vec3 up_hill = q * Vec3::UnitY();
        sim::Scene s;
        s.pallet.size_mm = Vec2(1500, 700);
        // The carton's 400 along the trays' slope, reaching 100 mm beyond their high side.
        sim::SceneBox carton = box_at(0, Vec3(60, y, 90), yaw + 90.0);
        carton.box.T_world_box.translation() +=
            50.0 * Vec3(up_hill.x(), up_hill.y(), 0.0).normalized();
        s.boxes.push_back(carton);
        // Tray centres: the lowest bottom edge (local y = -150, z = -60) 0.5 mm above the carton.
        const double centre_z = 180.5 + 60.0 * std::cos(t) + 150.0 * std::sin(t);
        for (double side : {-1.0, 1.0}) {
          sim::SceneBox tray = box_at(1, Vec3::Zero(), 0.0);
          tray.box.T_world_box =
              make_pose(Vec3(60, y, centre_z) + q * Vec3(side * 100.5, 0, 0),
                        q * Quat(Eigen::AngleAxisd(deg2rad(90.0), Vec3::UnitZ())));
          s.boxes.push_back(tray);
        }
        const auto r = detect_boxes(sweep(s), db, sweep_config());
        for (const DetectedBox& d : r.boxes)
          EXPECT_FALSE(db.models[static_cast<size_t>(d.model)].model.name == "carton" &&
                       (d.box.centre() - s.boxes[0].box.centre()).norm() > 20.0)
              << tilt << " " << yaw << " " << y;
      }
}

TEST(Detect3d, TwoTiltedTraysMakingACartonTopAreNeverOneCarton) {
  // Two trays 1 mm apart tilted 8 deg together, their tops a carton's 400 x 300, 300 mm and more
  // above the pallet: their walls end 120 mm below the top (the rays pass under them there), so
  // nothing refutes them. Nor when a tray stands flush under each (their walls run on to 240 mm,
  // where a tray would continue them). The last three poses: tilted 7-9 deg about the sweep, 120
  // and 250 mm beside its path, where on a flush tray one bin of the wall showed a look past it
  // before 240 mm (range noise), the most of 1920 such poses (docs/detect3d.md).
  const auto db = build_model_database(models());
  for (const auto& [yaw, tilt, y] :
       {std::tuple{20.0, 8.0, -30.0}, std::tuple{65.0, 8.0, -30.0}, std::tuple{0.0, 9.0, -250.0},
        std::tuple{0.0, 9.0, -120.0}, std::tuple{0.0, 7.0, -250.0}})
    for (bool stacked : {false, true}) {
      const Vec3 c(60, y, 420);
      const Quat q(Eigen::AngleAxisd(deg2rad(tilt), Vec3::UnitX()) *
                   Eigen::AngleAxisd(deg2rad(yaw), Vec3::UnitZ()));
      sim::Scene t;
      t.pallet.size_mm = Vec2(1500, 700);
      for (double side : {-1.0, 1.0})
        for (int level = 0; level < (stacked ? 2 : 1); ++level) {
          sim::SceneBox tray = box_at(1, c, 0.0);
          tray.box.T_world_box =
              make_pose(c + q * Vec3(side * 100.5, 0, 30 - 120.0 * level),
                        q * Quat(Eigen::AngleAxisd(deg2rad(90.0), Vec3::UnitZ())));
          t.boxes.push_back(tray);
        }
      const auto rt = detect_boxes(sweep(t), db, sweep_config());
      for (const DetectedBox& b : rt.boxes)
        EXPECT_EQ(db.models[static_cast<size_t>(b.model)].model.name, "tray")
            << yaw << " " << tilt << " " << y << " " << stacked;
    }
}

// Model set A of the other-sizes checks (/work/gen/A.json): a small box's top (320 x 240) is
// two small boxes on end (150 x 240 tops, 320 tall) 20 mm apart.
const std::vector<BoxModel>& models_a() {
  static const std::vector<BoxModel> m{{"big", Vec3(500, 350, 250)},
                                       {"small", Vec3(320, 240, 150)}};
  return m;
}

// A small box of set A standing on its 240 x 150 end (320 tall), centre of its top at `top`,
// its 150 side turned yaw_deg from x.
sim::SceneBox small_on_end(const Vec3& top, double yaw_deg) {
  sim::SceneBox b;
  b.model = "small";
  b.box.size_mm = models_a()[1].size_mm;
  const Quat q(Eigen::AngleAxisd(deg2rad(yaw_deg), Vec3::UnitZ()) *
               Eigen::AngleAxisd(deg2rad(90.0), Vec3::UnitY()));
  b.box.T_world_box = make_pose(top - Vec3(0, 0, 160), q);
  return b;
}

TEST(Detect3d, TwoBoxesWhoseGapMakesABiggerFacesOutlineAreNeverOneBox) {
  // Two small boxes on end, 15-25 mm apart: their tops' outline is a small box's top lying flat
  // (320 x 240 within 5 mm), the pallet 320 mm below (no small box's height) or, on a big box
  // lying flat, 570 mm. The scan lines across the gap show it, and a gap as wide as the sides
  // require is never taken for an unseen joint, across or along the sweep and beside its path.
  const auto db = build_model_database(models_a());
  for (double gap : {15.0, 25.0})
    for (double yaw : {0.0, 70.0, 90.0})
      for (double y : {0.0, 160.0})
        for (bool on_big : {false, true}) {
          sim::Scene s;
          s.pallet.size_mm = Vec2(1500, 700);
          const Vec3 c(41, y, on_big ? 570.0 : 320.0);
          const Vec3 across(std::cos(deg2rad(yaw)), std::sin(deg2rad(yaw)), 0.0);
          if (on_big) {
            sim::SceneBox big;
            big.model = "big";
            big.box.size_mm = models_a()[0].size_mm;
            big.box.T_world_box =
                make_pose(Vec3(41, y, 125), Quat(Eigen::AngleAxisd(deg2rad(yaw), Vec3::UnitZ())));
            s.boxes.push_back(big);
          }
          for (double side : {-1.0, 1.0})
            s.boxes.push_back(small_on_end(c + side * (75.0 + 0.5 * gap) * across, yaw));
          const auto r = detect_boxes(sweep(s), db, sweep_config());
          for (const DetectedBox& d : r.boxes) {
            bool true_box = false;
            for (const sim::SceneBox& b : s.boxes) true_box = true_box || find(r, db, b) == &d;
            EXPECT_TRUE(true_box) << gap << " " << yaw << " " << y << " " << on_big << " at "
                                  << d.box.centre().transpose();
          }
        }
}

TEST(Detect3d, ABoxTopThatTwoBoxesCouldOnlyMakeWithAGapSeenNowhereIsOneBox) {
  // The top of a stack of three small boxes lying flat (450 mm up): the pallet lies 450 mm below,
  // the boxes under it are hidden, and nothing shows what the top box stands on. Two small boxes
  // on end making its top would need a 20 mm gap between them; scan lines crossing the middle
  // cleanly refute that, where a 1 mm joint could not have been seen (refused without the rule:
  // seam_side_points beyond any side's points).
  const auto db = build_model_database(models_a());
  for (double yaw : {90.0, 60.0, 45.0}) {
    sim::Scene s;
    s.pallet.size_mm = Vec2(1500, 700);
    for (int level = 0; level < 3; ++level) {
      sim::SceneBox b;
      b.model = "small";
      b.box.size_mm = models_a()[1].size_mm;
      b.box.T_world_box = make_pose(Vec3(41, 0, 75 + 150 * level),
                                    Quat(Eigen::AngleAxisd(deg2rad(yaw), Vec3::UnitZ())));
      s.boxes.push_back(b);
    }
    const OrganizedCloud cloud = sweep(s);
    const auto r = detect_boxes(cloud, db, sweep_config());
    const DetectedBox* d = find(r, db, s.boxes[2]);
    ASSERT_NE(d, nullptr) << yaw;
    EXPECT_LT((d->grasp_position - Vec3(41, 0, 450)).norm(), 5.0) << yaw;
    EXPECT_LT(yaw_error_deg(d->box, s.boxes[2].box), 1.0) << yaw;
    EXPECT_EQ(r.boxes.size(), 1u) << yaw;
    Detect3dConfig without = sweep_config();
    without.recognition.seam_side_points = 100000;
    const auto w = detect_boxes(cloud, db, without);
    EXPECT_EQ(find(w, db, s.boxes[2]), nullptr) << yaw;
    EXPECT_GT(w.recognition.rejections[static_cast<size_t>(Rejection::kAmbiguousTiling)], 0) << yaw;
  }
}

// Model set D (/work/gen/D.json): the small box's top (250 x 180) is two small boxes on their
// sides (250 x 100 tops) only if they stuck out 20 mm beyond it together.
const std::vector<BoxModel>& models_d() {
  static const std::vector<BoxModel> m{{"s1", Vec3(250, 180, 100)}, {"s2", Vec3(350, 250, 200)}};
  return m;
}

// A box of set D lying flat, or on its long side (its 100 axis across, turned yaw_deg from x).
sim::SceneBox box_d(int model, const Vec3& centre, double yaw_deg, bool on_side = false) {
  sim::SceneBox b;
  b.model = models_d()[static_cast<size_t>(model)].name;
  b.box.size_mm = models_d()[static_cast<size_t>(model)].size_mm;
  Quat q(Eigen::AngleAxisd(deg2rad(yaw_deg), Vec3::UnitZ()));
  if (on_side) q = q * Quat(Eigen::AngleAxisd(deg2rad(90.0), Vec3::UnitX()));
  b.box.T_world_box = make_pose(centre, q);
  return b;
}

TEST(Detect3d, ABoxTopThatTwoBoxesCouldOnlyMakeLongerIsOneBox) {
  // The top of a stack of four small boxes of set D lying flat (400 mm up): nothing shows what
  // it stands on (the pallet 400 mm below, the boxes under it hidden). Two small boxes on their
  // sides side by side would make a top 200 mm across, the face's measured extent is 180
  // (refused before). Not with its sides along or across the sweep (yaw 0 / 90 deg): every scan
  // line meets the edges at the same place between two beams (or lines), which leaves the extent
  // open by more than 20 mm (measured_edges).
  const auto db = build_model_database(models_d());
  for (double yaw : {60.0, 35.0}) {
    sim::Scene s;
    s.pallet.size_mm = Vec2(1500, 700);
    for (int level = 0; level < 4; ++level)
      s.boxes.push_back(box_d(0, Vec3(41, -20, 50 + 100 * level), yaw));
    const auto r = detect_boxes(sweep(s), db, sweep_config());
    const DetectedBox* d = find(r, db, s.boxes[3]);
    ASSERT_NE(d, nullptr) << yaw;
    EXPECT_LT((d->grasp_position - Vec3(41, -20, 400)).norm(), 5.0) << yaw;
    EXPECT_LT(yaw_error_deg(d->box, s.boxes[3].box), 1.0) << yaw;
    EXPECT_EQ(r.boxes.size(), 1u) << yaw;
  }
}

TEST(Detect3d, TwoBoxesOnTheirSidesAreNeverOneBoxOfEitherModel) {
  // Two small boxes of set D on their long sides 0.5 / 3 mm apart (tops 250 x 200.5-203 mm
  // together, 180 tall), on the pallet or on a large box lying flat: neither one small box lying
  // flat (250 x 180, 20 mm narrower) nor a large box on its end (250 x 200, 350 tall).
  const auto db = build_model_database(models_d());
  for (double gap : {0.5, 3.0})
    for (double yaw : {0.0, 60.0, 90.0})
      for (bool on_large : {false, true}) {
        sim::Scene s;
        s.pallet.size_mm = Vec2(1500, 700);
        const double base = on_large ? 200.0 : 0.0;
        if (on_large) s.boxes.push_back(box_d(1, Vec3(41, 100, 100), yaw + 90.0));
        const Vec3 across(-std::sin(deg2rad(yaw)), std::cos(deg2rad(yaw)), 0.0);
        for (double side : {-1.0, 1.0})
          s.boxes.push_back(
              box_d(0, Vec3(41, 100, base + 90) + side * (50.0 + 0.5 * gap) * across, yaw, true));
        const auto r = detect_boxes(sweep(s), db, sweep_config());
        for (const DetectedBox& d : r.boxes) {
          bool true_box = false;
          for (const sim::SceneBox& b : s.boxes) true_box = true_box || find(r, db, b) == &d;
          EXPECT_TRUE(true_box) << gap << " " << yaw << " " << on_large << " at "
                                << d.box.centre().transpose();
        }
      }
}

// A tray lying on the pallet with its near side (toward the sweep path, 250 mm off the pallet's
// axis) in the occlusion shadow of a carton on its side 5 mm away (300 mm tall, longer than the
// tray along that side): the top face is seen up to the shadow, about 40 mm short of that side.
// `long_across`: the tray's long axis runs across the sweep path (the hidden side is a short side).
struct ShadowScene {
  sim::Scene scene;
  OrganizedCloud cloud;
  Detect3dConfig config;
};
ShadowScene tray_in_a_shadow(bool long_across) {
  ShadowScene out;
  out.scene.pallet.size_mm = Vec2(1500, 700);
  const double half_y = long_across ? 150.0 : 100.0;
  sim::SceneBox lying = box_at(1, Vec3(40, -45 - half_y, 60), long_across ? 97.0 : 7.0);
  sim::SceneBox standing;  // a carton on its side: 400 x 180 footprint, 300 tall
  standing.model = "carton";
  standing.box.size_mm = models()[0].size_mm;
  standing.box.T_world_box =
      make_pose(Vec3(40, 50, 150), Quat(Eigen::AngleAxisd(deg2rad(90), Vec3::UnitX())));
  out.scene.boxes = {lying, standing};
  sim::SweepConfig sc;
  sc.lms.seed = 11;
  sc.start_world.y() = 250.0;
  out.cloud = sim::SweepSensor(sc).scan(out.scene).cloud;
  out.config = Detect3dConfig::sweep();
  out.config.rays_cloud = SensorRays::swept(sc.start_world, sc.direction_world);
  return out;
}

TEST(Detect3d, ATraySideInATallerNeighboursShadowIsPlacedByTheModelSize) {
  // The far short side and both long sides are backed by drops; the extent across the hidden
  // side can only be the tray's (the carton faces of that width are 20 mm narrower, which the
  // long sides' measured edges rule out). Without the rule the side refuses the tray.
  const ShadowScene s = tray_in_a_shadow(true);
  const auto db = build_model_database(models());
  const auto r = detect_boxes(s.cloud, db, s.config);
  const DetectedBox* d = find(r, db, s.scene.boxes[0]);
  ASSERT_NE(d, nullptr);
  EXPECT_NE(d->hidden_sides, 0);
  const Vec3 top = s.scene.boxes[0].box.T_world_box.translation() + Vec3(0, 0, 60);
  EXPECT_LT((d->grasp_position - top).norm(), 5.0);
  EXPECT_LT(rad2deg(std::acos(std::min(1.0, d->grasp_normal.dot(Vec3::UnitZ())))), 1.0);
  EXPECT_LT(yaw_error_deg(d->box, s.scene.boxes[0].box), 1.0);
  for (const DetectedBox& b : r.boxes)
    EXPECT_TRUE(find(r, db, s.scene.boxes[0]) == &b || find(r, db, s.scene.boxes[1]) == &b);
  Detect3dConfig without = s.config;
  without.recognition.hidden_sides = false;
  const auto r0 = detect_boxes(s.cloud, db, without);
  EXPECT_EQ(find(r0, db, s.scene.boxes[0]), nullptr);
}

TEST(Detect3d, AHiddenSideThatAnotherModelsFaceCouldEndUnderIsRefused) {
  // The tray's short axis (200) across the shadow: a carton standing on its end (top 300 x 180)
  // would show the same, its hidden side 20 mm nearer, still in the shadow. Refused, with the
  // reason; nothing else is reported there.
  const ShadowScene s = tray_in_a_shadow(false);
  const auto db = build_model_database(models());
  const auto r = detect_boxes(s.cloud, db, s.config);
  EXPECT_EQ(find(r, db, s.scene.boxes[0]), nullptr);
  EXPECT_GT(r.recognition.rejections[static_cast<size_t>(Rejection::kHiddenExtent)], 0);
  for (const DetectedBox& b : r.boxes) EXPECT_EQ(find(r, db, s.scene.boxes[1]), &b);
}

TEST(Detect3d, TwoTraysWhoseGapFallsBetweenScanLinesAreSplitRight) {
  // Two trays along the sweep 6 mm apart, the gap (x 1.5 .. 7.5) between two scan lines (x 0
  // and 10): no scan line shows it, their tops make one flat region 606 x 200. Twice a tray top
  // long plus a hidden gap; the pallet one tray height below and nothing 300 below (five trays
  // on their 200 x 120 ends would stand there): both trays, flush with the region's ends.
  const auto db = build_model_database(models());
  sim::Scene s;
  s.pallet.size_mm = Vec2(1500, 700);
  s.boxes = {box_at(1, Vec3(-148.5, 20, 60), 0.0), box_at(1, Vec3(157.5, 20, 60), 0.0)};
  const auto r = detect_boxes(sweep(s), db, sweep_config());
  ASSERT_EQ(r.boxes.size(), 2u);
  for (const sim::SceneBox& t : s.boxes) {
    const DetectedBox* d = find(r, db, t);
    ASSERT_NE(d, nullptr);
    EXPECT_EQ(d->vertex, -1);  // from the face region: no vertex hypothesis is backed there
    EXPECT_LT((d->grasp_position - (t.box.centre() + Vec3(0, 0, 60))).norm(), 5.0);
    EXPECT_LT(yaw_error_deg(d->box, t.box), 1.0);
  }
}

TEST(Detect3d, ASplitPairWhoseRowFitsOtherFacesIsRefused) {
  // The two trays of the test above, each on a tray it hides: the pallet lies 240 mm below,
  // neither one tray height (what the pair would stand on) nor 300 (five trays on their ends).
  // Their 606 mm region fits both: refused, with the reason.
  const auto db = build_model_database(models());
  sim::Scene s;
  s.pallet.size_mm = Vec2(1500, 700);
  s.boxes = {box_at(1, Vec3(-148.5, 20, 60), 0.0), box_at(1, Vec3(-148.5, 20, 180), 0.0),
             box_at(1, Vec3(157.5, 20, 60), 0.0), box_at(1, Vec3(157.5, 20, 180), 0.0)};
  const auto r = detect_boxes(sweep(s), db, sweep_config());
  EXPECT_TRUE(r.boxes.empty());
  EXPECT_GT(r.recognition.rejections[static_cast<size_t>(Rejection::kAmbiguousSplit)], 0);
}

TEST(Detect3d, ASplitRowEndBesideANarrowGapIsRefused) {
  // The two trays of the split test, and a third 3.5 mm beyond the second: the gap (307.5 ..
  // 311) holds the scan line at 310, the next line lies on the third tray, level. Such a gap
  // puts the second tray's end next to a line, where the row's placement (mid-way in the line
  // step) is up to 5 mm off: that end is refused, with the reason; the first, placed from its
  // own outer side, is reported within the bars.
  const auto db = build_model_database(models());
  sim::Scene s;
  s.pallet.size_mm = Vec2(1500, 700);
  s.boxes = {box_at(1, Vec3(-148.5, 20, 60), 0.0), box_at(1, Vec3(157.5, 20, 60), 0.0),
             box_at(1, Vec3(461.0, 20, 60), 0.0)};
  const auto r = detect_boxes(sweep(s), db, sweep_config());
  const DetectedBox* first = find(r, db, s.boxes[0]);
  ASSERT_NE(first, nullptr);
  EXPECT_LT((first->grasp_position - (s.boxes[0].box.centre() + Vec3(0, 0, 60))).norm(), 5.0);
  EXPECT_EQ(find(r, db, s.boxes[1]), nullptr);
  EXPECT_GT(r.recognition.rejections[static_cast<size_t>(Rejection::kSplitEndNotFixed)], 0);
  for (const DetectedBox& d : r.boxes) EXPECT_TRUE(&d == first || find(r, db, s.boxes[2]) == &d);
  // Without the rule the second tray is reported too (placed with its end at 305 mm).
  Detect3dConfig without = sweep_config();
  without.recognition.split_narrow_min_pixels = 1 << 20;
  const auto r0 = detect_boxes(sweep(s), db, without);
  EXPECT_NE(find(r0, db, s.boxes[1]), nullptr);
}

// The carton of scenario s centred at `centre` (10 mm): detected from a face region (no vertex)
// within the grasp bars (5 mm, 1 deg of yaw), and no false box; nullptr (a failure) otherwise.
const sim::SceneBox* expect_carton_from_region(const sim::Scenario3d& s, const Vec3& centre) {
  const auto db = build_model_database(models());
  const sim::SceneBox* box = nullptr;
  for (const sim::SceneBox& b : s.scene.boxes)
    if (b.model == "carton" && (b.box.centre() - centre).norm() < 10.0) box = &b;
  if (box == nullptr) {
    ADD_FAILURE() << "no carton at " << centre.transpose();
    return nullptr;
  }
  const auto r = detect_boxes(s.cloud, db, sim::detection_config_for(s));
  const DetectedBox* d = find(r, db, *box);
  if (d == nullptr) {
    ADD_FAILURE() << "carton at " << centre.transpose() << " not detected";
    return nullptr;
  }
  EXPECT_EQ(d->vertex, -1);
  EXPECT_LT((d->grasp_position - (box->box.centre() + Vec3(0, 0, 90))).norm(), 5.0);
  EXPECT_LT(yaw_error_deg(d->box, box->box), 1.0);
  EXPECT_EQ(sim::score_detections(s, r, db).false_boxes, 0);
  return box;
}

TEST(Detect3d, ASplitRowEndsOwnFacePastItsPlacedSideIsNoNarrowGap) {
  // Neat scene (eval3d seed 45): two cartons along the sweep (top at 300), their gap between two
  // scan lines; the far one (yaw 1 deg) has no neighbour beyond its outer side, the tray layer
  // lies 180 below. Placed mid-way in the line step, that side came out 3.5 mm short of the
  // carton's: its own last face row (the yaw spreads it over 5 mm along the sweep) lay 0-4 mm
  // past the placed side, level, and was taken for a neighbour across a narrow gap (main dc43da7:
  // refused, split_end_not_fixed). A level face past a gap's line starts half a step beyond it.
  const sim::Scenario3d s =
      sim::simulate_scenario(sim::SceneKind::neat, sim::SensorKind::sweep, 45);
  EXPECT_NE(expect_carton_from_region(s, Vec3(411, 162, 210)), nullptr);
}

TEST(Detect3d, ASplitRowIsNotDecidedByANeighboursTopBesideOneEnd) {
  // A carton (400 x 300, 400 along the sweep, top at 300) flush on two trays it hides, a carton
  // on the pallet 6 mm beyond one end (top at 180: one tray height below; the gap falls between
  // two scan lines). The top could be two trays' tops on a hidden carton as well as a carton on
  // hidden trays: the neighbour's top beside one end is no surface under the other end, whose
  // sides all show the pallet 300 below. The split is refused (with the reason), no tray is
  // reported on the carton (with the row decided by a surface beside either end, both tray ends
  // were, in the cell's sweep one 105 mm off the carton's top centre).
  const auto db = build_model_database(models());
  sim::Scene s;
  s.pallet.size_mm = Vec2(1500, 700);
  s.boxes = {box_at(1, Vec3(-201, -20, 60), 90.0), box_at(1, Vec3(1, -20, 60), 90.0),
             box_at(0, Vec3(-100, -20, 210), 0.0), box_at(0, Vec3(256, 10, 90), 90.0)};
  const auto r = detect_boxes(sweep(s), db, sweep_config());
  for (const DetectedBox& d : r.boxes)
    EXPECT_TRUE(find(r, db, s.boxes[2]) == &d || find(r, db, s.boxes[3]) == &d)
        << d.box.centre().transpose();
  EXPECT_GT(r.recognition.rejections[static_cast<size_t>(Rejection::kAmbiguousSplit)], 0);
}

TEST(Detect3d, ASplitRowOfCartonsIsToldFromTraysOnTheirSidesByTheSupportsHeight) {
  // Neat scene (eval3d seed 9): two cartons 400 x 300 along the sweep on a tray layer, their
  // gap between two scan lines: one flat region. Six trays on their sides (300 x 120 tops, 200
  // tall) would fit it too; their height is 20 mm from a carton's, inside two support
  // tolerances, but the tray layer lies 180 mm below the outer sides (with 5 mm range noise
  // ~95 % of its pixels lie within 10 mm of 180, ~2 % within 10 mm of 200). The outer carton is
  // found; without telling heights 20 mm apart, the split is refused.
  const auto db = build_model_database(models());
  const sim::Scenario3d s = sim::simulate_scenario(sim::SceneKind::neat, sim::SensorKind::sweep, 9);
  const sim::SceneBox* outer = nullptr;
  for (const sim::SceneBox& b : s.scene.boxes)
    if (b.model == "carton" && (b.box.centre() - Vec3(-408, 0, 210)).norm() < 10.0) outer = &b;
  ASSERT_NE(outer, nullptr);
  Detect3dConfig config = sim::detection_config_for(s);
  const auto r = detect_boxes(s.cloud, db, config);
  EXPECT_NE(find(r, db, *outer), nullptr);
  EXPECT_EQ(sim::score_detections(s, r, db).false_boxes, 0);
  config.recognition.support_resolution_mm = config.recognition.support_tolerance_mm;
  const auto coarse = detect_boxes(s.cloud, db, config);
  EXPECT_EQ(find(coarse, db, *outer), nullptr);
  EXPECT_GT(coarse.recognition.rejections[static_cast<size_t>(Rejection::kAmbiguousSplit)], 0);
}

// Neat scene `seed`: the `model` box centred at near_centre is found from its face region's split
// pair within the grasp bars (its grasp face half_height above its centre), the one at
// far_centre, the row's other end, once and from its vertex; no false box.
void expect_split_with_vertex_end(std::uint64_t seed, const std::string& model,
                                  const Vec3& near_centre, const Vec3& far_centre,
                                  double half_height) {
  const auto db = build_model_database(models());
  const sim::Scenario3d s =
      sim::simulate_scenario(sim::SceneKind::neat, sim::SensorKind::sweep, seed);
  const sim::SceneBox* near_end = nullptr;
  const sim::SceneBox* far_end = nullptr;
  for (const sim::SceneBox& b : s.scene.boxes) {
    if (b.model != model) continue;
    if ((b.box.centre() - near_centre).norm() < 10.0) near_end = &b;
    if ((b.box.centre() - far_centre).norm() < 10.0) far_end = &b;
  }
  ASSERT_NE(near_end, nullptr);
  ASSERT_NE(far_end, nullptr);
  const auto r = detect_boxes(s.cloud, db, sim::detection_config_for(s));
  const DetectedBox* d = find(r, db, *near_end);
  ASSERT_NE(d, nullptr);
  EXPECT_EQ(d->vertex, -1);  // from the region's split pair
  EXPECT_LT((d->grasp_position - (near_end->box.centre() + Vec3(0, 0, half_height))).norm(), 5.0);
  EXPECT_LT(yaw_error_deg(d->box, near_end->box), 1.0);
  const DetectedBox* f = find(r, db, *far_end);
  ASSERT_NE(f, nullptr);
  EXPECT_GE(f->vertex, 0);
  EXPECT_EQ(sim::score_detections(s, r, db).false_boxes, 0);
}

TEST(Detect3d, ASplitRowWhoseOtherEndWasVerifiedFromAVertexIsSplit) {
  // Neat scene (eval3d seed 26): three cartons in a row along the sweep on a tray layer, gaps
  // between scan lines: one flat region. Its far end carton is verified first from a vertex;
  // the row's split pair then finds that end overlapping it. That end is the verified box
  // itself (not another): it fixes the row's outer side there, so the near end carton, which
  // passes its own tests, is decided by the row and found within the grasp bars, and the far
  // one is not reported twice.
  expect_split_with_vertex_end(26, "carton", Vec3(-408, 0, 210), Vec3(408, 0, 210), 90.0);
}

TEST(Detect3d, ASplitRowEndWhoseOwnHypothesisMissedTheVerifiedBoxThereIsThatBox) {
  // Neat scene (eval3d seed 9057): a row of trays along the sweep on a carton layer; the tray at
  // x = 0 and the one at x = 208 meet across a gap (~8 mm) that falls between scan lines, and
  // their tops make one flat region. The one at 208 is verified first from a vertex; the row's
  // pair places its far end with the hidden gap at half a line step, off that box, and that
  // hypothesis is refused (main c9dd12c: the tray at 0 was refused, may_be_another_split). The
  // end is then examined at the verified box's pose: the row is decided and the tray at 0
  // (placed from its own outer side) is found within the grasp bars.
  expect_split_with_vertex_end(9057, "tray", Vec3(0, 0, 240), Vec3(208, 0, 240), 60.0);
}

TEST(Detect3d, ASplitRowEndWhoseOtherEndFailsIsDecidedByTheHeightItStandsOnAlone) {
  // Neat scene (eval3d seed 7060): a carton (300 along the sweep, top at 300) on a tray layer,
  // its top one flat region with the next carton's across a gap between scan lines; that one's
  // far side faces another hidden gap, so the row's far end is refused by its side tests (main
  // c9dd12c: both refused, may_be_another_split). The near end alone: the tray layer 180 below
  // two of its sides, and every other face of its width refuted by the heights there (a tray on
  // its side, 200 tall, 20 mm from a carton's: told apart within half that difference). Placed
  // from its own outer side, within the grasp bars.
  const sim::Scenario3d s =
      sim::simulate_scenario(sim::SceneKind::neat, sim::SensorKind::sweep, 7060);
  const sim::SceneBox* end = expect_carton_from_region(s, Vec3(-311, 0, 210));
  ASSERT_NE(end, nullptr);
  // With a model whose top has the carton top's width (400) and its height but is 500 long
  // along the row, the height the end stands on no longer tells the faces apart: the end is not
  // decided alone (nothing is reported from the region there).
  std::vector<BoxModel> more = models();
  more.push_back({"long", Vec3(500, 400, 180)});
  const auto db_more = build_model_database(more);
  const auto r_more = detect_boxes(s.cloud, db_more, sim::detection_config_for(s));
  for (const DetectedBox& x : r_more.boxes)
    EXPECT_FALSE(x.vertex == -1 && (x.box.centre() - end->box.centre()).norm() < 60.0)
        << db_more.models[static_cast<size_t>(x.model)].model.name << " at "
        << x.box.centre().transpose();
  EXPECT_GT(r_more.recognition.rejections[static_cast<size_t>(Rejection::kAmbiguousSplit)], 0);
}

TEST(Detect3d, ASplitRowsFarEndIsDecidedAloneWhenItsNearEndsHypothesisMissesTheBox) {
  // Neat scene (eval3d seed 2027): two cartons along the sweep on a tray layer, their gap
  // between two scan lines: one flat region. The row's hypothesis places its near end 9 mm off
  // that carton (the region ends a line short there, beside a gap holding a line), so its side
  // tests refuse it; its face was seen, so the far end is examined too (main 8f88ea1: never) and
  // decided alone by the tray layer 180 below it: found within the grasp bars.
  const sim::Scenario3d s =
      sim::simulate_scenario(sim::SceneKind::neat, sim::SensorKind::sweep, 2027);
  EXPECT_NE(expect_carton_from_region(s, Vec3(409, 0, 210)), nullptr);
}

TEST(Detect3d, ACartonLayerOnTraysIsNotTiledOrSplitByTheWallsInItsGaps) {
  // Neat scenes (eval3d seeds 2023, 9042): 2 x 2 cartons 400 x 300 (400 along the sweep) on a
  // tray layer, gaps of 5-30 mm. Each top could be two trays' 300 x 200 tops, their joint
  // parallel to the scan lines; the tray layer lies one carton height below the outer sides.
  // The oblique beams into the gaps between the cartons see their walls (and mixed pixels) at
  // every depth, one tray height below too: that is no surface the trays could stand on, so
  // every carton is found (it was refused as may_be_touching_boxes), and no pair of trays.
  const auto db = build_model_database(models());
  for (const std::uint64_t seed : {2023u, 9042u}) {
    const sim::Scenario3d s =
        sim::simulate_scenario(sim::SceneKind::neat, sim::SensorKind::sweep, seed);
    Detect3dConfig config = sim::detection_config_for(s);
    const sim::ScenarioScore sc = sim::score_detections(s, detect_boxes(s.cloud, db, config), db);
    EXPECT_EQ(sc.false_boxes, 0) << seed;
    EXPECT_GE(sc.eligible, 4) << seed;
    EXPECT_EQ(sc.eligible_detected, sc.eligible) << seed;
    // Taking every pixel below a side for a surface, the cartons are refused (and a split row's
    // tray ends pass their height test on the walls: tray pairs are reported on cartons).
    config.recognition.support_level_mm = 0.0;
    const sim::ScenarioScore all = sim::score_detections(s, detect_boxes(s.cloud, db, config), db);
    EXPECT_LE(all.eligible_detected, sc.eligible - 4) << seed;
  }
}

// eval3d --models D.json jumbled seed 12: a 250 x 180 x 100 box on its side, its grasp normal
// 1.37 deg off (its 250 x 100 face alone fixes the tilt to ~0.5 deg, 1 sigma). It is refused
// after the refinement, the refusal counted and traced on the hypothesis it came from; without
// the refusal it is reported with that normal.
TEST(Detect3d, ABoxWhoseGraspNormalTheDataDoNotFixIsRefused) {
  sim::Scenario3dConfig sc;
  sc.scene.models = {{"s1", Vec3(250, 180, 100)}, {"s2", Vec3(350, 250, 200)}};
  const sim::Scenario3d s =
      sim::simulate_scenario(sim::SceneKind::jumbled, sim::SensorKind::sweep, 12, sc);
  const auto db = build_model_database(s.models);
  const Vec3 at(155.2, -135.2, 190.0);
  const auto truth = std::find_if(s.truth.begin(), s.truth.end(), [&](const sim::BoxTruth& t) {
    return (t.box.centre() - at).norm() < 1.0;
  });
  ASSERT_NE(truth, s.truth.end()) << "not the scene measured";
  auto near = [&](const DetectedBox& d) { return (d.box.centre() - at).norm() < 20.0; };
  Detect3dConfig config = sim::detection_config_for(s);
  const Detect3dResult r = detect_boxes(s.cloud, db, config);
  EXPECT_TRUE(std::none_of(r.boxes.begin(), r.boxes.end(), near));
  const auto refused = static_cast<size_t>(Rejection::kNormalNotFixed);
  EXPECT_GE(r.recognition.rejections[refused], 1);
  EXPECT_EQ(r.refinements.size(), r.boxes.size());
  int traced = 0;
  for (const HypothesisRecord& h : r.recognition.trace)
    traced += h.rejection == Rejection::kNormalNotFixed && (h.box.centre() - at).norm() < 20.0;
  EXPECT_EQ(traced, 1);
  config.refinement.max_normal_sigma_deg = 0.0;
  const Detect3dResult all = detect_boxes(s.cloud, db, config);
  EXPECT_EQ(all.boxes.size(),
            r.boxes.size() + static_cast<size_t>(r.recognition.rejections[refused]));
  const auto kept = std::find_if(all.boxes.begin(), all.boxes.end(), near);
  ASSERT_NE(kept, all.boxes.end());
  EXPECT_GT(sim::detection_error(*kept, *truth).grasp_normal_deg, 1.0);
}

// A row of three boxes of `model` along the sweep, `gap_mm` apart, their faces' `along`-wide
// axis along x, the middle one centred at x = x_mm; `rotation` turns the model box so that this
// face is up. Scan lines lie at x = 10 k: with x_mm = 5 and even gaps (as the neat layers' 5 mm
// grid) every side across x lies midway between two lines.
sim::Scene row_of(const BoxModel& model, const Quat& rotation, double along, double gap_mm,
                  double x_mm = 5.0) {
  sim::Scene s;
  s.pallet.size_mm = Vec2(1500, 700);
  const double height = (rotation * model.size_mm).cwiseAbs().z();
  for (int i = -1; i <= 1; ++i) {
    sim::SceneBox b;
    b.model = model.name;
    b.box.size_mm = model.size_mm;
    b.box.T_world_box = make_pose(Vec3(x_mm + i * (along + gap_mm), 40, 0.5 * height), rotation);
    s.boxes.push_back(b);
  }
  return s;
}

// Every box reported on the row is one of its boxes, as its own model.
void expect_only_row_boxes(const Detect3dResult& r, const ModelDatabase& db, const sim::Scene& s,
                           const std::string& what) {
  for (const DetectedBox& d : r.boxes) {
    EXPECT_EQ(db.models[static_cast<size_t>(d.model)].model.name, s.boxes[0].model) << what;
    EXPECT_TRUE(find(r, db, s.boxes[0]) == &d || find(r, db, s.boxes[1]) == &d ||
                find(r, db, s.boxes[2]) == &d)
        << what;
  }
}

// Rows of the first model's faces are found, each as itself, and rows of the second model's
// face of nearly that size (on end) are never taken for the first; nor is either row taken for
// the other model wherever it lies against the scan lines and whatever its gaps. `real`: the
// boxes' true sizes when they are off their models (default: the models').
void expect_rows_told_apart(const std::vector<BoxModel>& two, double along_first,
                            double along_second, std::vector<BoxModel> real = {}) {
  const auto db = build_model_database(two);
  if (real.empty()) real = two;
  const Quat flat(Eigen::AngleAxisd(deg2rad(90), Vec3::UnitZ()));
  const Quat on_end(Eigen::AngleAxisd(deg2rad(90), Vec3::UnitY()));
  for (const auto& [model, rotation, along] :
       {std::tuple{real[0], flat, along_first}, std::tuple{real[1], on_end, along_second}}) {
    const sim::Scene s = row_of(model, rotation, along, 20.0);
    const auto r = detect_boxes(sweep(s), db, sweep_config());
    expect_only_row_boxes(r, db, s, model.name);
    if (model.name == two[0].name) {
      for (const sim::SceneBox& b : s.boxes)
        EXPECT_NE(find(r, db, b), nullptr) << model.name << " " << b.box.centre().transpose();
    }
    for (const auto& [gap, x] : {std::pair{7.0, 0.0}, std::pair{12.0, 2.5}, std::pair{30.0, 7.5}}) {
      const sim::Scene moved = row_of(model, rotation, along, gap, x);
      expect_only_row_boxes(detect_boxes(sweep(moved), db, sweep_config()), db, moved,
                            model.name + " gap " + std::to_string(gap) + " x " + std::to_string(x));
    }
  }
}

TEST(Detect3d, ARowsFacesAreToldFromAnotherModelsByEdgesBetweenScanLines) {
  // D's models: s1's 250 x 180 top vs s2's 250 x 200 end. The sides across the sweep are seen
  // only every 10 mm, so each edge lies somewhere between its last sample on the face and the
  // first one off it: a row of s1 (the face's extent 170-190 mm) is no row of s2 ends, and a row
  // of s2 on end (190-210 mm) is never taken for s1.
  expect_rows_told_apart({{"s1", Vec3(250, 180, 100)}, {"s2", Vec3(350, 250, 200)}}, 180, 200);
  // A's models: the small top 320 x 240 vs the big end 350 x 250. 240 vs 250 is within what
  // the grid leaves open, 320 vs 350 is not: one axis refutes the other face.
  expect_rows_told_apart({{"small", Vec3(320, 240, 150)}, {"big", Vec3(500, 350, 250)}}, 240, 250);
}

// Real boxes are up to RecognitionConfig::model_size_tolerance_mm off their models: s1 tops 2 mm
// long (182) and s2 ends 2 mm short (198) along the row are still never taken for each other.
TEST(Detect3d, BoxesAFewMillimetresOffTheirModelsAreNotTakenForAnother) {
  expect_rows_told_apart({{"s1", Vec3(250, 180, 100)}, {"s2", Vec3(350, 250, 200)}}, 182, 198,
                         {{"s1", Vec3(250, 182, 100)}, {"s2", Vec3(350, 250, 198)}});
}

// One model's end is the other's top (300 x 200): no edge tells the faces apart, only what the
// face stands on (the box's height under it). A long box on its end (500 tall) with the top of a
// short box lying on a long one 150 mm below it and 40 mm beside it (where a short box there
// could stand) is never taken for a short box, whichever model is tried first (main 042e1bc:
// with the short model first it was; set J of eval3d --models, 7 false in 30 jumbled sweeps);
// lone boxes on the pallet, which shows their height, are still found.
TEST(Detect3d, AModelsEndThatIsAnotherModelsTopIsToldByTheHeightItStandsOn) {
  const std::vector<BoxModel> m{{"long", Vec3(500, 300, 200)}, {"short", Vec3(300, 200, 150)}};
  const Mat3 on_end = Eigen::AngleAxisd(deg2rad(90), Vec3::UnitY()).toRotationMatrix();
  for (const bool long_first : {true, false}) {
    const auto db = build_model_database(long_first ? m : std::vector<BoxModel>{m[1], m[0]});
    sim::Scene lone, beside;
    lone.pallet.size_mm = beside.pallet.size_mm = Vec2(1500, 700);
    const Mat3 yawed = Eigen::AngleAxisd(deg2rad(35), Vec3::UnitZ()).toRotationMatrix();
    lone.boxes = {test::scene_box(Vec3(-283, 41, 75), m[1].size_mm, yawed, "short"),
                  test::scene_box(Vec3(277, -36, 250), m[0].size_mm, yawed * on_end, "long")};
    // The long box on end spans x -200..0; the short box's top (z 350) spans x 40..340.
    beside.boxes = {test::scene_box(Vec3(-100, 60, 250), m[0].size_mm, on_end, "long"),
                    test::scene_box(Vec3(290, 60, 100), m[0].size_mm, Mat3::Identity(), "long"),
                    test::scene_box(Vec3(190, 60, 275), m[1].size_mm, Mat3::Identity(), "short")};
    for (const sim::Scene* s : {&lone, &beside}) {
      const auto r = detect_boxes(sweep(*s), db, sweep_config());
      for (const DetectedBox& d : r.boxes) {
        bool true_box = false;
        for (const sim::SceneBox& b : s->boxes) true_box = true_box || find(r, db, b) == &d;
        EXPECT_TRUE(true_box) << long_first << " " << s->boxes.size() << ": "
                              << db.models[static_cast<size_t>(d.model)].model.name << " at "
                              << d.box.centre().transpose();
      }
      if (s != &lone) continue;
      for (const sim::SceneBox& b : s->boxes)
        EXPECT_NE(find(r, db, b), nullptr) << long_first << " " << b.model;
    }
  }
}

TEST(Detect3d, AnEmptyPalletGivesNoBox) {
  sim::Scene s;
  s.pallet.size_mm = Vec2(1500, 700);
  const auto db = build_model_database(models());
  const auto r = detect_boxes(sweep(s), db, Detect3dConfig::sweep());
  EXPECT_TRUE(r.boxes.empty());
  EXPECT_EQ(r.chosen, -1);
}

TEST(Detect3d, BadInput) {
  const auto db = build_model_database(models());
  OrganizedCloud c;
  c.width = 3;
  c.height = 2;
  c.points_mm.resize(5);
  EXPECT_THROW(detect_boxes(c, db, Detect3dConfig::sweep()), std::invalid_argument);
  c.points_mm.resize(6, Vec3::Constant(NAN));
  Detect3dConfig bad = Detect3dConfig::sweep();
  bad.up_cloud = Vec3::Zero();
  EXPECT_THROW(detect_boxes(c, db, bad), std::invalid_argument);
  // An all-invalid cloud is not an error: nothing is seen, nothing reported.
  EXPECT_TRUE(detect_boxes(c, db, Detect3dConfig::sweep()).boxes.empty());
}

}  // namespace
}  // namespace depal::algo
