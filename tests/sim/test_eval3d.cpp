#include <gtest/gtest.h>

#include <numeric>

#include "depal/geometry/pose.hpp"
#include "depal/sim/eval3d.hpp"

namespace depal::sim {
namespace {

const algo::ModelDatabase& db() {
  static const algo::ModelDatabase d = algo::build_model_database(SceneGenConfig::default_models());
  return d;
}

// A free tray (300 x 200 x 120) standing on the pallet at yaw 20 deg, top fully seen.
BoxTruth tray_truth() {
  BoxTruth t;
  t.index = 0;
  t.model = "tray";
  t.box.size_mm = Vec3(300, 200, 120);
  t.box.T_world_box =
      make_pose(Vec3(100, -50, 60), Quat(Eigen::AngleAxisd(deg2rad(20), Vec3::UnitZ())));
  t.visible_fraction[5] = 1.0;
  t.grasp_face = 5;
  t.grasp_position_world = Vec3(100, -50, 120);
  return t;
}

// Corners of the tray's top face, in the order of the face frame (u = box x, v = box y).
std::array<Vec3, 4> top_corners(const BoxTruth& t) {
  const algo::FaceFrame ff = algo::face_frame(t.box, 5);
  return {ff.centre - ff.half.x() * ff.u - ff.half.y() * ff.v,
          ff.centre + ff.half.x() * ff.u - ff.half.y() * ff.v,
          ff.centre + ff.half.x() * ff.u + ff.half.y() * ff.v,
          ff.centre - ff.half.x() * ff.u + ff.half.y() * ff.v};
}

algo::EdgeLine line_between(const Vec3& a, const Vec3& b) {
  algo::EdgeLine l;
  l.start = a;
  l.end = b;
  l.line.point = a;
  l.line.direction = (b - a).normalized();
  return l;
}

TEST(Eval3d, AMissWithoutLinesIsLostAtTheEdges) {
  const algo::Detect3dResult r;
  std::string detail;
  EXPECT_EQ(miss_reason(tray_truth(), r, db(), {}, &detail), "no_edge_lines");
  EXPECT_NE(detail.find("tray at (100, -50, 60)"), std::string::npos) << detail;
}

TEST(Eval3d, OppositeSidesAloneGiveNoVertexEither) {
  const auto c = top_corners(tray_truth());
  algo::Detect3dResult r;
  r.lines = {line_between(c[0], c[1]), line_between(c[2], c[3])};
  EXPECT_EQ(miss_reason(tray_truth(), r, db(), {}), "no_edge_lines");
  // Two adjacent sides (a few mm off, as fitted lines are) could make a vertex.
  r.lines = {line_between(c[0] + Vec3(3, 0, 0), c[1]), line_between(c[1], c[2] + Vec3(0, 4, 0))};
  EXPECT_EQ(miss_reason(tray_truth(), r, db(), {}), "no_vertex");
}

TEST(Eval3d, AMissWithAVertexIsLostInRecognition) {
  const BoxTruth t = tray_truth();
  const auto c = top_corners(t);
  algo::Detect3dResult r;
  algo::SceneVertex v;
  v.position = c[1] + Vec3(5, -5, 2);
  r.vertices = {v};
  EXPECT_EQ(miss_reason(t, r, db(), {}), "no_hypothesis");
  // A hypothesis of another model, and one far from the box, do not count.
  auto record = [&](int model, const Vec3& offset, int stage, std::optional<algo::Rejection> why) {
    algo::HypothesisRecord h;
    h.model = model;  // models: 0 = carton, 1 = tray
    h.hypothesis = t.box;
    h.hypothesis.T_world_box.translation() += offset;
    h.box = stage > 0 ? t.box : h.hypothesis;
    h.stage = stage;
    h.rejection = why;
    return h;
  };
  r.recognition.trace = {record(1, Vec3(80, 0, 0), 0, algo::Rejection::kCoverage),
                         record(0, Vec3::Zero(), 0, algo::Rejection::kCoverage)};
  EXPECT_EQ(miss_reason(t, r, db(), {}), "no_hypothesis");
  // Near hypotheses: the reason of the one that got furthest (a later refinement stage).
  r.recognition.trace.push_back(record(1, Vec3(15, 10, 0), 0, algo::Rejection::kContradiction));
  EXPECT_EQ(miss_reason(t, r, db(), {}), "rejected_seen_through_box");
  r.recognition.trace.push_back(record(1, Vec3(15, 10, 0), 2, algo::Rejection::kSideSupport));
  EXPECT_EQ(miss_reason(t, r, db(), {}), "rejected_side_without_edge");
  r.recognition.trace.push_back(record(1, Vec3(15, 10, 0), 2, std::nullopt));
  EXPECT_EQ(miss_reason(t, r, db(), {}), "verified_off_pose");
}

TEST(Eval3d, EveryEligibleBoxIsDetectedOrHasAMissReason) {
  for (SceneKind kind : {SceneKind::jumbled, SceneKind::neat}) {
    const Scenario3d s = simulate_scenario(kind, SensorKind::sweep, 3);
    const algo::Detect3dResult r = algo::detect_boxes(s.cloud, db(), detection_config_for(s));
    const ScenarioScore sc = score_detections(s, r, db());
    const int missed = std::accumulate(sc.misses.begin(), sc.misses.end(), 0,
                                       [](int a, const auto& m) { return a + m.second; });
    EXPECT_EQ(sc.eligible_detected + missed, sc.eligible);
    EXPECT_EQ(static_cast<int>(sc.miss_descriptions.size()), missed);
    EXPECT_GT(sc.eligible, 0);
  }
}

// Precision holds for box types the detector was not developed on (docs/models/A..H.json: sizes
// that nearly tile each other, three models, one model, a cube, two near-equal sizes, a model's
// end that is another's top, three models of one footprint): no false
// box and no wrong pick on sweeps of every scene kind, and some boxes are found.
TEST(Eval3d, OtherBoxTypesGiveNoFalseBox) {
  const std::vector<std::vector<algo::BoxModel>> sets{
      {{"big", Vec3(500, 350, 250)}, {"small", Vec3(320, 240, 150)}},
      {{"one", Vec3(360, 260, 200)}},
      {{"m1", Vec3(450, 300, 200)}, {"m2", Vec3(300, 225, 150)}, {"m3", Vec3(600, 400, 250)}},
      {{"s1", Vec3(250, 180, 100)}, {"s2", Vec3(350, 250, 200)}},
      {{"cube", Vec3(300, 300, 300)}, {"flat", Vec3(400, 200, 150)}},
      {{"f1", Vec3(420, 310, 210)}, {"f2", Vec3(390, 290, 160)}},
      {{"p", Vec3(500, 300, 200)}, {"q", Vec3(300, 200, 150)}},
      {{"h200", Vec3(350, 250, 200)},
       {"h150", Vec3(350, 250, 150)},
       {"h250", Vec3(350, 250, 250)}}};
  for (const auto& models : sets) {
    Eval3dConfig c;
    c.seed = 11;
    c.count = 3;
    c.sensors = {SensorKind::sweep};
    c.scenario.scene.models = models;
    for (const Eval3dRow& row : run_eval3d(c)) {
      SCOPED_TRACE(models.front().name + " " + std::string(to_string(row.scene)));
      EXPECT_EQ(row.total.false_boxes, 0);
      EXPECT_EQ(row.total.graspable_wrong, 0);
      EXPECT_GT(row.total.correct, 0);
    }
  }
}

// A tilted box's top (set J's short box, 300 x 200, 4.8 deg) split along the sweep into two of
// its own ends (150 x 200, 300 tall) side by side: the one box lying flat that the whole top could
// be stands on a surface seen beside one end only, which refutes nothing for a box under both
// ends (main db34568: both ends reported, 2 false; jumbled seed 23 of eval3d --models set J).
TEST(Eval3d, ATiltedTopIsNotSplitIntoTwoEndsWhenItsSupportShowsBesideOneEnd) {
  Scenario3dConfig config;
  config.scene.models = {{"p", Vec3(500, 300, 200)}, {"q", Vec3(300, 200, 150)}};
  const Scenario3d s = simulate_scenario(SceneKind::jumbled, SensorKind::sweep, 23, config);
  const algo::ModelDatabase d = algo::build_model_database(config.scene.models);
  const ScenarioScore sc =
      score_detections(s, algo::detect_boxes(s.cloud, d, detection_config_for(s)), d);
  EXPECT_EQ(sc.false_boxes, 0);
  EXPECT_GT(sc.correct, 0);
}

TEST(Eval3d, RotationErrorIgnoresTheCuboidSymmetries) {
  const Mat3 R = Eigen::AngleAxisd(0.3, Vec3(1, 2, 3).normalized()).toRotationMatrix();
  const Vec3 distinct(400, 300, 180), square_top(300, 300, 180), cube(300, 300, 300);
  auto turn = [](double deg, const Vec3& axis) {
    return Eigen::AngleAxisd(deg2rad(deg), axis.normalized()).toRotationMatrix();
  };
  EXPECT_NEAR(box_rotation_error_deg(R * Vec3(-1, -1, 1).asDiagonal(), R, distinct), 0.0, 1e-6);
  EXPECT_NEAR(box_rotation_error_deg(R * turn(5, Vec3::UnitZ()), R, distinct), 5.0, 1e-6);
  // A quarter turn about z maps a square-topped box onto itself, not a 400 x 300 one.
  const Mat3 quarter_z = R * turn(90, Vec3::UnitZ());
  EXPECT_NEAR(box_rotation_error_deg(quarter_z, R, distinct), 90.0, 1e-6);
  EXPECT_NEAR(box_rotation_error_deg(quarter_z, R, square_top), 0.0, 1e-6);
  // A quarter turn about x only maps a cube onto itself; a cube's diagonal turn too.
  const Mat3 quarter_x = R * turn(90, Vec3::UnitX());
  EXPECT_NEAR(box_rotation_error_deg(quarter_x, R, square_top), 90.0, 1e-6);
  EXPECT_NEAR(box_rotation_error_deg(quarter_x, R, cube), 0.0, 1e-6);
  EXPECT_NEAR(box_rotation_error_deg(R * turn(120, Vec3(1, 1, 1)), R, cube), 0.0, 1e-6);
  EXPECT_NEAR(box_rotation_error_deg(quarter_x * turn(3, Vec3::UnitY()), R, cube), 3.0, 1e-6);
}

}  // namespace
}  // namespace depal::sim
