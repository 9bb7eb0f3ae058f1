#include <gtest/gtest.h>

#include "depal/sim/layer_eval.hpp"

namespace depal::sim {
namespace {

TruthCorner truth(Vec2 p, double seen_a, double seen_b, int beams = 40) {
  TruthCorner t;
  t.position_sensor = p;
  // Sides at -45 / +45 deg: the corner faces the sensor squarely (incidence 45 deg).
  t.side_rad = {deg2rad(-45.0), deg2rad(45.0)};
  t.visible_mm = {seen_a + 3.0, seen_b + 3.0};  // the last beam falls short of the side's end
  t.seen_mm = {seen_a, seen_b};
  t.beams = {beams, beams};
  return t;
}

algo::Corner detection(const TruthCorner& t, Vec2 offset = Vec2::Zero(), double rot_deg = 0.0) {
  algo::Corner c;
  c.position = t.position_sensor + offset;
  c.side_rad = {t.side_rad[1] + deg2rad(rot_deg), t.side_rad[0] + deg2rad(rot_deg)};  // order free
  c.magnitude_rad = deg2rad(90.0 + rot_deg);
  return c;
}

TEST(LayerEval, PerfectDetectionsAndErrors) {
  CornerEvaluator ev;
  const auto t1 = truth(Vec2(600, 0), 200, 150), t2 = truth(Vec2(900, 200), 300, 100);
  ev.add({t1, t2}, {detection(t1), detection(t2, Vec2(3, -4), 1.0)});
  const auto r = ev.result();
  EXPECT_EQ(r.truth_corners, 2);
  EXPECT_EQ(r.matched, 2);
  EXPECT_EQ(r.false_corners, 0);
  EXPECT_DOUBLE_EQ(r.recall(), 1.0);
  EXPECT_NEAR(r.distance_mm.mean, 2.5, 1e-9);  // (0 + 5) / 2
  EXPECT_NEAR(r.x_mm.mean, 1.5, 1e-9);
  EXPECT_NEAR(r.y_mm.mean, 2.0, 1e-9);
  EXPECT_NEAR(r.orientation_deg.mean, 0.5, 1e-9);
  EXPECT_NEAR(r.magnitude_deg.mean, 0.5, 1e-9);
  EXPECT_NEAR(r.max_distance_mm, 5.0, 1e-9);
}

TEST(LayerEval, ClassifiesByTheSeenSidesAndTheBeams) {
  const CornerEvaluator ev;
  EXPECT_EQ(ev.classify(truth(Vec2(600, 0), 70, 200)), TruthClass::kCounted);
  EXPECT_EQ(ev.classify(truth(Vec2(600, 0), 69, 200)), TruthClass::kBoundaryBand);
  EXPECT_EQ(ev.classify(truth(Vec2(600, 0), 50, 200)), TruthClass::kBoundaryBand);
  EXPECT_EQ(ev.classify(truth(Vec2(600, 0), 49, 200)), TruthClass::kShortSide);
  // Grazing incidence alone excludes nothing: 3 observing beams over 100 mm still count.
  EXPECT_EQ(ev.classify(truth(Vec2(600, 0), 100, 200, 3)), TruthClass::kCounted);
  EXPECT_EQ(ev.classify(truth(Vec2(600, 0), 100, 200, 2)), TruthClass::kFewBeams);
  // Two beams 40 mm apart on a side visible over 80 mm: unobservable, not short.
  auto sparse = truth(Vec2(600, 0), 40, 200, 2);
  sparse.visible_mm[0] = 80.0;
  EXPECT_EQ(ev.classify(sparse), TruthClass::kFewBeams);
  // A side hidden after 45 mm is short whatever the beams.
  auto hidden = truth(Vec2(600, 0), 40, 200, 1);
  EXPECT_EQ(ev.classify(hidden), TruthClass::kShortSide);
  // Enough beams, but they cover only 45 mm of a longer visible side (mixed pixels beyond).
  auto covered = truth(Vec2(600, 0), 45, 200, 6);
  covered.visible_mm[0] = 120.0;
  EXPECT_EQ(ev.classify(covered), TruthClass::kShortSide);
}

TEST(LayerEval, MissesFalseCornersAndDontCare) {
  CornerEvaluator ev;
  const auto seen = truth(Vec2(600, 0), 200, 150);
  const auto band = truth(Vec2(700, 100), 65, 150);         // within 10 mm of 60: don't care
  const auto short_side = truth(Vec2(800, -100), 40, 150);  // not a corner by definition
  const auto sparse = truth(Vec2(900, 0), 200, 150, 2);     // 2 beams: no line, don't care
  const auto missed = truth(Vec2(1000, 0), 200, 200);
  const auto grazing = truth(Vec2(1100, 300), 120, 200, 4);  // counted: a miss
  algo::Corner far;
  far.position = Vec2(100, 100);
  ev.add({seen, band, short_side, sparse, missed, grazing},
         {detection(seen), detection(band), detection(short_side), detection(sparse), far});
  const auto r = ev.result();
  EXPECT_EQ(r.truth_corners, 3);  // seen, missed, grazing
  EXPECT_EQ(r.matched, 1);
  EXPECT_EQ(r.short_side, 1);
  EXPECT_EQ(r.few_beams, 1);
  EXPECT_EQ(r.boundary_band, 1);
  EXPECT_EQ(r.ignored_few_beams, 1);
  EXPECT_EQ(r.ignored_boundary_band, 1);
  EXPECT_EQ(r.false_corners, 2);  // short side, far
  EXPECT_EQ(r.false_short_side, 1);
  EXPECT_EQ(r.detected, 5);
  EXPECT_DOUBLE_EQ(r.recall(), 1.0 / 3.0);
  EXPECT_DOUBLE_EQ(r.false_rate(), 0.4);
}

TEST(LayerEval, StrictConfigCountsEverySeenCorner) {
  CornerEvalConfig strict;
  strict.boundary_band_mm = 0.0;
  strict.min_beams = 0;
  CornerEvaluator ev(strict);
  const auto band = truth(Vec2(700, 100), 65, 150);
  const auto sparse = truth(Vec2(900, 0), 200, 150, 2);
  const auto short_side = truth(Vec2(800, -100), 59, 150);
  ev.add({band, sparse, short_side}, {detection(band)});
  const auto r = ev.result();
  EXPECT_EQ(r.truth_corners, 2);
  EXPECT_EQ(r.short_side, 1);
  EXPECT_EQ(r.matched, 1);
  EXPECT_EQ(r.ignored(), 0);
  EXPECT_EQ(r.dont_care(), 0);
}

}  // namespace
}  // namespace depal::sim
