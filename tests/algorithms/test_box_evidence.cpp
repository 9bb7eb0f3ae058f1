#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>

#include "depal/algorithms/box_evidence.hpp"
#include "depal/algorithms/range_filter.hpp"
#include "depal/geometry/pose.hpp"
#include "depal/sim/scenario3d.hpp"
#include "depal/sim/sweep.hpp"
#include "support/evidence_expect.hpp"

namespace depal::algo {
namespace {

// A 2 mm grid cloud (z up): a 100 x 60 mm face at z = 50 centred at the origin, the floor at
// z = -130 around it.
OrganizedCloud face_on_floor() {
  OrganizedCloud c;
  c.width = 151;
  c.height = 121;
  c.points_mm.resize(static_cast<size_t>(c.width * c.height));
  for (int r = 0; r < c.height; ++r)
    for (int col = 0; col < c.width; ++col) {
      const double x = -150.0 + 2.0 * col + 0.5, y = -120.0 + 2.0 * r + 0.5;
      const bool on = std::abs(x) <= 50.0 && std::abs(y) <= 30.0;
      c.at(r, col) = Vec3(x, y, on ? 50.0 : -130.0);
    }
  return c;
}

// Evidence whose region covers the face's pixels.
BoxEvidence region_of_face() {
  BoxEvidence ev;
  ev.row_min = 45;
  ev.row_max = 75;
  ev.col_min = 50;
  ev.col_max = 100;
  return ev;
}

FaceFrame face(double half_u, double half_v, const Vec3& centre) {
  OrientedBox b;
  b.size_mm = Vec3(2 * half_u, 2 * half_v, 180);
  b.T_world_box.translation() = centre - Vec3(0, 0, 90);
  return face_frame(b, 5);
}

// The box of the face (100 x 60 x 180, top at z = 50) and its evidence under rays along -z,
// seeded at the face centre.
BoxEvidence measure_face(const OrganizedCloud& c, int descent_px) {
  OrientedBox b;
  b.size_mm = Vec3(100, 60, 180);
  b.T_world_box.translation() = Vec3(0, 0, -40);
  EvidenceConfig config;
  config.side_descent_px = descent_px;
  EvidenceWorkspace ws;
  return measure_box(c, b, Vec2(75, 60), SensorRays::parallel(-Vec3::UnitZ()), config, ws);
}

TEST(BoxEvidence, ASideFaceSeenObliquelyOrNotAtAllLeadsToTheDrop) {
  // Beyond the +x side (x > 50): a 20 mm band that gives no return (a side face at grazing
  // incidence), or the side face itself, seen obliquely: points at the side going down.
  for (bool no_return : {true, false}) {
    OrganizedCloud c = face_on_floor();
    for (int r = 0; r < c.height; ++r)
      for (int col = 0; col < c.width; ++col) {
        Vec3& p = c.at(r, col);
        const double out = p.x() - 50.0;
        if (std::abs(p.y()) > 30.0 || out <= 0.0 || out > 20.0) continue;
        p = no_return ? Vec3::Constant(std::nan(""))
                      : Vec3(50.5, p.y(), 50.0 - 4.0 * std::ceil(out / 2.0));
      }
    // A line scanner's test looks 3 pixels outward: the +x side has no drop there.
    const BoxEvidence near = measure_face(c, 0);
    EXPECT_EQ(near.side_support[1], 0.0) << no_return;
    EXPECT_EQ(near.side_support[0], 1.0) << no_return;
    const BoxEvidence far = measure_face(c, 12);
    EXPECT_EQ(far.side_support[1], 1.0) << no_return;
    EXPECT_EQ(far.min_side_support(), 1.0) << no_return;
  }
  // The face continuing at its height beyond the band is no side, however far it is searched.
  OrganizedCloud c = face_on_floor();
  for (int r = 0; r < c.height; ++r)
    for (int col = 0; col < c.width; ++col) {
      Vec3& p = c.at(r, col);
      if (std::abs(p.y()) <= 30.0 && p.x() > 50.0 && p.x() <= 90.0)
        p = p.x() <= 60.0 ? Vec3::Constant(std::nan("")) : Vec3(p.x(), p.y(), 50.0);
    }
  EXPECT_EQ(measure_face(c, 12).side_support[1], 0.0);
}

TEST(BoxEvidence, ANoReturnBandBacksASideOnlyWhereAGapBetweenLevelFacesExplainsIt) {
  // Beyond the +x side (x > 50) a band of no-return pixels, then the face's level again (a
  // neighbour of one height). Rays from a camera 1.5 m above, 0.1 rad off the vertical across
  // the side: in a gap they meet its walls at 84 deg incidence (no return beyond 75) and get
  // 0.1 x 180 mm = 18 mm across within the box's height before reaching the floor.
  auto measure = [](double band_mm, double tan_across, double neighbour_dz) {
    OrganizedCloud c = face_on_floor();
    for (Vec3& p : c.points_mm) {
      const double out = p.x() - 50.0;
      if (std::abs(p.y()) > 30.0 || out <= 0.0) continue;
      p = out <= band_mm ? Vec3::Constant(std::nan("")) : Vec3(p.x(), p.y(), 50.0 + neighbour_dz);
    }
    OrientedBox b;
    b.size_mm = Vec3(100, 60, 180);
    b.T_world_box.translation() = Vec3(0, 0, -40);
    EvidenceConfig config;
    config.side_descent_px = 40;
    config.no_return_incidence_deg = 75.0;
    EvidenceWorkspace ws;
    const SensorRays rays = SensorRays::central(Vec3(50.0 - 1500.0 * tan_across, 0, 1550));
    return measure_box(c, b, Vec2(75, 60), rays, config, ws);
  };
  EXPECT_EQ(measure(10.0, 0.1, 0.0).side_support[1], 1.0);
  // Wider than the rays get across within the box's height: they would have seen the floor.
  EXPECT_EQ(measure(30.0, 0.1, 0.0).side_support[1], 0.0);
  // Rays 0.3 rad off the vertical meet the walls at 73 deg: the far wall would have returned.
  EXPECT_EQ(measure(10.0, 0.3, 0.0).side_support[1], 0.0);
  // A riser beyond the band: the face may continue under the neighbour.
  EXPECT_EQ(measure(10.0, 0.1, 30.0).side_support[1], 0.0);
  // A lower neighbour (less than the 20 mm step down) ends the face as well.
  EXPECT_EQ(measure(10.0, 0.1, -15.0).side_support[1], 1.0);
}

TEST(BoxEvidence, SideProfilesShowTheSupportOneBoxHeightBelow) {
  const FaceFrame ff = face(50, 30, Vec3(0, 0, 50));
  const auto prof = side_profiles(face_on_floor(), ff, region_of_face(), 10.0, 40.0, 30);
  for (int sd = 0; sd < 4; ++sd) {
    ASSERT_FALSE(prof[static_cast<size_t>(sd)].empty()) << sd;
    for (const Vec2& q : prof[static_cast<size_t>(sd)]) {
      EXPECT_GE(q.x(), -10.0);
      EXPECT_LE(q.x(), 40.0);
      // Inside the face: on its plane; outside: the floor 180 below.
      EXPECT_NEAR(q.y(), q.x() <= 0.0 ? 0.0 : 180.0, 1e-9) << sd << " " << q.x();
    }
  }
}

TEST(BoxEvidence, SideProfilesOfLevelSurfacesLeaveOutAGapsWallAndMixedPixels) {
  // Beyond the +u side, three columns (x 60.5 .. 64.5) step down 40 mm per pixel, as a narrow
  // gap's mixed pixels or a wall seen by oblique beams: at 40, 80 and 120 mm below the face.
  OrganizedCloud c = face_on_floor();
  for (int r = 0; r < c.height; ++r)
    for (int k = 0; k < 3; ++k) c.at(r, 105 + k).z() = 50.0 - 40.0 * (k + 1);
  const FaceFrame ff = face(50, 30, Vec3(0, 0, 50));
  auto depths = [](const std::vector<Vec2>& side) {
    int other = 0, floor = 0;
    for (const Vec2& q : side) {
      if (std::abs(q.y() - 180.0) < 1e-9)
        ++floor;
      else if (std::abs(q.y()) > 1e-9)
        ++other;
    }
    return std::pair{other, floor};
  };
  const auto all = side_profiles(c, ff, region_of_face(), 10.0, 40.0, 30);
  EXPECT_EQ(depths(all[1]).first, 3 * 30);  // the stripe's pixels across the side's 30 rows
  const auto level = side_profiles(c, ff, region_of_face(), 10.0, 40.0, 30, nullptr, 15.0);
  for (int sd = 0; sd < 4; ++sd) {
    const auto [other, floor] = depths(level[static_cast<size_t>(sd)]);
    EXPECT_EQ(other, 0) << sd;
    EXPECT_GT(floor, 0) << sd;  // the floor beyond the stripe (x 68.5 .. 90.5) stays
  }
  // Nor are the pixels with a neighbour across a step: the face's last one (x 48.5), the
  // floor's first (50.5) and the floor's on either side of the stripe (58.5, 66.5).
  for (const Vec2& q : level[1])
    for (const double step : {-1.5, 0.5, 8.5, 16.5}) EXPECT_GT(std::abs(q.x() - step), 1e-6);
  EXPECT_EQ(static_cast<int>(level[1].size()), 30 * (4 + 3 + 11));  // face, floor 2.5..6.5, 68.5..
}

TEST(BoxEvidence, FaceEdgesFindWhereTheFaceEnds) {
  // A hypothesis 10 mm too narrow along u and 6 mm too wide along v: the face continues 10 mm
  // beyond the u sides and ends 6 mm inside the v sides.
  const FaceFrame ff = face(40, 36, Vec3(0, 0, 50));
  const auto prof = side_profiles(face_on_floor(), ff, region_of_face(), 30.0, 30.0, 30);
  const auto e = face_edges(prof, 2.0, 15.0);
  for (int sd = 0; sd < 4; ++sd) ASSERT_TRUE(e[static_cast<size_t>(sd)].has_value()) << sd;
  // Samples every 2 mm (x, y = 2k + 0.5 - 150 / -120): the edges (10, -6) lie between the last
  // face sample and the first floor sample.
  const std::array<std::pair<double, double>, 4> between{
      std::pair{9.5, 11.5}, std::pair{8.5, 10.5}, std::pair{-6.5, -4.5}, std::pair{-7.5, -5.5}};
  for (size_t sd = 0; sd < 4; ++sd) {
    EXPECT_DOUBLE_EQ(e[sd]->inner, between[sd].first) << sd;
    EXPECT_DOUBLE_EQ(e[sd]->outer, between[sd].second) << sd;
  }
  // A face that never ends within the profile has no edge.
  const std::vector<std::vector<Vec2>> flat{{Vec2(-5, 0.5), Vec2(0, -1), Vec2(5, 2)}};
  EXPECT_FALSE(face_edges(flat, 2.0, 15.0)[0].has_value());
  // Sampled every 10 mm (a side along the sweep's lines), with a mixed pixel 30 mm down nearer
  // than the first floor sample: the edge lies between -5 and +1; the face sample beyond the
  // mixed one (a noisy one, or a neighbour's) is no edge; a profile starting off the face has
  // no face sample, so both ends are its first sample.
  const std::vector<std::vector<Vec2>> lines{
      {Vec2(-25, 1), Vec2(-15, -2), Vec2(-5, 0.5), Vec2(1, 30), Vec2(3, 2), Vec2(5, 120),
       Vec2(6, 120), Vec2(15, 120)},
      {Vec2(-3, 120), Vec2(7, 120)}};
  const auto l = face_edges(lines, 3.0, 15.0);
  ASSERT_TRUE(l[0] && l[1]);
  EXPECT_DOUBLE_EQ(l[0]->inner, -5.0);
  EXPECT_DOUBLE_EQ(l[0]->outer, 1.0);
  EXPECT_DOUBLE_EQ(l[1]->inner, -3.0);
  EXPECT_DOUBLE_EQ(l[1]->outer, -3.0);
}

OrientedBox box_at(const Vec3& size, const Vec3& centre) {
  OrientedBox b;
  b.size_mm = size;
  b.T_world_box.translation() = centre;
  return b;
}

// The pixel (col, row) of face_on_floor nearest to (x, y).
Vec2 pixel_of(double x, double y) {
  return Vec2((x + 149.5) / 2.0, (y + 119.5) / 2.0);
}

TEST(BoxEvidence, MeasureBoxOnTheTrueBox) {
  // The 100 x 60 face (1500 pixels, 2 mm grid) of a 180 mm box standing on the floor, seen by
  // parallel rays from above: all of it is support on the grasp face (+z), nothing is seen
  // through or above the box, and every side drops to the floor. The region (rays through the
  // box grown by 15 mm) is 65 x 45 pixels.
  EvidenceWorkspace ws;
  const BoxEvidence ev =
      measure_box(face_on_floor(), box_at(Vec3(100, 60, 180), Vec3(0, 0, -40)), pixel_of(10, 5),
                  SensorRays::parallel(-Vec3::UnitZ()), EvidenceConfig{}, ws);
  EXPECT_TRUE(ev.seeded);
  EXPECT_EQ(ev.grasp_face, 5);
  EXPECT_EQ(ev.region_pixels, 65 * 45);
  EXPECT_EQ(ev.row_min, 38);
  EXPECT_EQ(ev.row_max, 82);
  EXPECT_EQ(ev.col_min, 43);
  EXPECT_EQ(ev.col_max, 107);
  EXPECT_EQ(ev.support, 1500);
  EXPECT_EQ(ev.face_points, 1500);
  EXPECT_EQ(ev.contradictions, 0);
  EXPECT_EQ(ev.on_top, 0);
  EXPECT_DOUBLE_EQ(ev.coverage, 1.0);
  ASSERT_TRUE(ev.face_plane.has_value());
  EXPECT_NEAR(ev.face_plane->rms, 0.0, 1e-9);
  for (double support : ev.side_support) EXPECT_DOUBLE_EQ(support, 1.0);
  // A box 40 mm higher: the face's rays pass through its volume.
  const BoxEvidence high =
      measure_box(face_on_floor(), box_at(Vec3(100, 60, 180), Vec3(0, 0, 0)), pixel_of(10, 5),
                  SensorRays::parallel(-Vec3::UnitZ()), EvidenceConfig{}, ws);
  EXPECT_EQ(high.support, 0);
  EXPECT_EQ(high.contradictions, 35 * 15);  // within the box shrunk by the 15 mm margin
}

TEST(BoxEvidence, RangeNoiseOnAFlatFaceBacksNoSideInsideIt) {
  // The face with the LMS's range noise (Gaussian, 5 mm sigma, clipped at 3 sigma), 20 noise
  // draws: two of its pixels often differ by more than the 20 mm step that marks a side, though
  // none lies 15 mm off the face's plane. A box 60 mm long at the face's -x end has its +x side
  // 40 mm inside the face, where the face runs on level: no step may back it (at main d2e08b1,
  // which measured the step from the side pixel instead of the plane, noise backed it here, and
  // half such a side on a pallet, where a tray placed 48 mm off verified). Its other sides and
  // every side of the true box stay backed.
  std::mt19937 rng(7);
  auto gauss = [&rng] {  // Box-Muller from the portable engine
    const double u1 = (static_cast<double>(rng()) + 1.0) / (std::mt19937::max() + 2.0);
    const double u2 = static_cast<double>(rng()) / std::mt19937::max();
    return std::clamp(5.0 * std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * kPi * u2), -15.0, 15.0);
  };
  const SensorRays rays = SensorRays::parallel(-Vec3::UnitZ());
  EvidenceWorkspace ws;
  int inner_points = 0;
  for (int draw = 0; draw < 20; ++draw) {
    OrganizedCloud c = face_on_floor();
    for (Vec3& p : c.points_mm)
      if (p.z() > 0.0) p.z() += gauss();
    const BoxEvidence shifted = measure_box(c, box_at(Vec3(60, 60, 180), Vec3(-20, 0, -40)),
                                            pixel_of(-20, 5), rays, EvidenceConfig{}, ws);
    ASSERT_TRUE(shifted.face_plane.has_value());
    inner_points += static_cast<int>(shifted.side_points[1].size());
    EXPECT_EQ(shifted.side_support[0], 1.0) << draw;
    EXPECT_EQ(shifted.side_support[2], 1.0) << draw;
    EXPECT_EQ(shifted.side_support[3], 1.0) << draw;
    const BoxEvidence truth = measure_box(c, box_at(Vec3(100, 60, 180), Vec3(0, 0, -40)),
                                          pixel_of(10, 5), rays, EvidenceConfig{}, ws);
    for (double support : truth.side_support) EXPECT_EQ(support, 1.0) << draw;
  }
  EXPECT_EQ(inner_points, 0);
}

using test::expect_same_evidence;

TEST(BoxEvidence, AReusedWorkspaceGivesTheSameEvidenceAsAFreshOne) {
  // First a box whose grasp face is the floor just beyond the face's +x side, then the true box
  // with a 0.2 mm margin, so the first floor pixel beyond that side lies outside its region:
  // what the first measurement found there must not leak into the second.
  const OrganizedCloud cloud = face_on_floor();
  const SensorRays rays = SensorRays::parallel(-Vec3::UnitZ());
  EvidenceConfig config;
  config.margin_mm = 0.2;
  const OrientedBox truth = box_at(Vec3(100, 60, 180), Vec3(0, 0, -40));
  const OrientedBox floor = box_at(Vec3(60, 60, 50), Vec3(80, 0, -155));
  EvidenceWorkspace fresh, reused;
  const BoxEvidence before = measure_box(cloud, floor, pixel_of(80, 0), rays, config, reused);
  EXPECT_GT(before.face_points, 0);
  const BoxEvidence a = measure_box(cloud, truth, pixel_of(10, 5), rays, config, fresh);
  const BoxEvidence b = measure_box(cloud, truth, pixel_of(10, 5), rays, config, reused);
  expect_same_evidence(a, b);
  for (double support : a.side_support) EXPECT_DOUBLE_EQ(support, 1.0);
  // The ray lengths computed once for the cloud give the same evidence.
  EvidenceWorkspace third;
  expect_same_evidence(
      a, measure_box(cloud, truth, pixel_of(10, 5), rays, config, third, ray_lengths(cloud, rays)));
}

TEST(BoxEvidence, RayLengthsOnTwoThreadsAreTheLengthsOfTheRays) {
  // The lower half of the rows measured on a second thread: the same lengths, each the distance
  // from the pixel's ray origin, 0 for a pixel without a return, for every kind of rays.
  OrganizedCloud cloud = face_on_floor();
  cloud.points_mm[3] = Vec3::Constant(std::nan(""));
  for (const SensorRays& rays :
       {SensorRays::parallel(-Vec3::UnitZ()), SensorRays::central(Vec3(20, -30, 1500)),
        SensorRays::swept(Vec3(0, 0, 1500), Vec3::UnitY())}) {
    const std::vector<double> serial = ray_lengths(cloud, rays);
    EXPECT_EQ(serial, ray_lengths(cloud, rays, true));
    EXPECT_EQ(serial[3], 0.0);
    const size_t last = cloud.points_mm.size() - 1;
    for (const size_t i : {size_t{0}, size_t{7}, last}) {
      const Vec3& p = cloud.points_mm[i];
      EXPECT_NEAR(serial[i], (p - rays.origin_for(p)).norm(), 1e-9);
    }
  }
}

TEST(BoxEvidence, LimitsStopAtTheFirstFailedTestAfterMeasuringWhatItNeeds) {
  // measure_box with limits stops at the first limit the box fails (recognition's order:
  // through the box, coverage, plane) and leaves the rest unmeasured; what it measured equals
  // the full measurement, and a box that fails none is measured in full.
  const OrganizedCloud cloud = face_on_floor();
  const SensorRays rays = SensorRays::parallel(-Vec3::UnitZ());
  const EvidenceConfig config;
  const OrientedBox truth = box_at(Vec3(100, 60, 180), Vec3(0, 0, -40));
  // 40 mm wider than the face along +x: the floor is seen through its part beyond the face.
  const OrientedBox wide = box_at(Vec3(140, 60, 180), Vec3(20, 0, -40));
  EvidenceLimits pass;
  pass.max_contradiction_fraction = 0.02;
  pass.min_coverage = 0.6;
  pass.max_plane_rms_mm = 8.0;
  pass.min_plane_cos = std::cos(deg2rad(3.0));
  EvidenceLimits no_coverage = pass, not_planar = pass;
  no_coverage.min_coverage = 1.01;
  not_planar.max_plane_rms_mm = -1.0;
  EvidenceWorkspace ws;
  auto measure = [&](const OrientedBox& box, const EvidenceLimits* limits) {
    return measure_box(cloud, box, pixel_of(10, 5), rays, config, ws, {}, limits);
  };
  const BoxEvidence full = measure(truth, nullptr);
  const BoxEvidence limited = measure(truth, &pass);
  EXPECT_TRUE(full.complete);
  EXPECT_TRUE(limited.complete);
  expect_same_evidence(full, limited);

  struct Case {
    OrientedBox box;
    const EvidenceLimits* limits;
    int measured;  // 1 = the region only, 2 = also the coverage, 3 = also the plane
  };
  for (const Case& c :
       {Case{wide, &pass, 1}, Case{truth, &no_coverage, 2}, Case{truth, &not_planar, 3}}) {
    const BoxEvidence all = measure(c.box, nullptr);
    const BoxEvidence ev = measure(c.box, c.limits);
    EXPECT_FALSE(ev.complete) << c.measured;
    // The full measurement fails the same test, first.
    const Vec3 normal = face_frame(c.box, all.grasp_face).normal;
    EXPECT_EQ(c.limits->contradicted(all), c.measured == 1);
    EXPECT_EQ(!c.limits->contradicted(all) && c.limits->uncovered(all), c.measured == 2);
    EXPECT_EQ(!c.limits->contradicted(all) && !c.limits->uncovered(all) &&
                  c.limits->not_planar(all, normal),
              c.measured == 3);
    EXPECT_EQ(ev.region_pixels, all.region_pixels);
    EXPECT_EQ(ev.support, all.support);
    EXPECT_EQ(ev.contradictions, all.contradictions);
    EXPECT_EQ(ev.on_top, all.on_top);
    EXPECT_EQ(ev.face_points, all.face_points);
    EXPECT_EQ(ev.coverage, c.measured >= 2 ? all.coverage : 0.0);
    EXPECT_EQ(ev.face_plane.has_value(), c.measured >= 3);
    for (size_t sd = 0; sd < 4; ++sd) {
      EXPECT_EQ(ev.side_support[sd], 0.0);
      EXPECT_TRUE(ev.side_points[sd].empty());
    }
  }
  EXPECT_GT(measure(wide, nullptr).contradictions, 0);
  EXPECT_GT(measure(wide, nullptr).coverage, 0.6);  // it would have passed the next test
}

}  // namespace
}  // namespace depal::algo

namespace depal::algo {
namespace {

// One box seen by the default sweep (LMS fan 1.5 m above the pallet, moving along x), filtered
// as the detector does; its rays.
struct SweptBox {
  OrientedBox box;
  OrganizedCloud cloud;
  SensorRays rays;
  Vec2 seed_pixel;  ///< the pixel nearest the grasp face centre
};

SweptBox sweep_of(const Vec3& size, const Vec3& centre, const Quat& rotation) {
  SweptBox out;
  out.box.size_mm = size;
  out.box.T_world_box = make_pose(centre, rotation);
  sim::Scene scene;
  scene.pallet.size_mm = Vec2(1500, 700);
  sim::SceneBox b;
  b.model = "box";
  b.box = out.box;
  scene.boxes = {b};
  const sim::SweepConfig sc;
  out.cloud = filter_range_image(sim::SweepSensor(sc).scan(scene).cloud, RangeFilterConfig{}).cloud;
  out.rays = SensorRays::swept(sc.start_world, sc.direction_world);
  const Vec3 top = face_frame(out.box, grasp_face_of(out.box)).centre;
  double best = 1e300;
  for (int r = 0; r < out.cloud.height; ++r)
    for (int col = 0; col < out.cloud.width; ++col) {
      const Vec3& p = out.cloud.at(r, col);
      if (OrganizedCloud::valid(p) && (p - top).squaredNorm() < best)
        best = (p - top).squaredNorm(), out.seed_pixel = Vec2(col, r);
    }
  return out;
}

Quat yaw_tilt(double yaw_deg, double tilt_deg) {
  return Quat(Eigen::AngleAxisd(deg2rad(tilt_deg), Vec3::UnitX()) *
              Eigen::AngleAxisd(deg2rad(yaw_deg), Vec3::UnitZ()));
}

// Sweeps of a 300 x 200 x 120 tray tilted 8 deg off the centre line, turned 63 deg far to the
// side, and tilted 6 deg lower down: oblique rays, tilted faces, turned sides.
std::vector<SweptBox> three_swept_trays() {
  const Vec3 tray(300, 200, 120);
  return {sweep_of(tray, Vec3(100, -40, 540), yaw_tilt(20, 8)),
          sweep_of(tray, Vec3(-200, 230, 540), yaw_tilt(63, 0)),
          sweep_of(tray, Vec3(250, 180, 300), yaw_tilt(-35, 6))};
}

TEST(BoxEvidence, SidesAreBackedWhereTheRaysPassBeyondThemNotWhereTheyLand) {
  // The pallet seen past a side lies where the ray lands: 0.6 m below a face tilted by 8 deg that
  // is ~80 mm "inside" the side along the face's axis, and along the fan's oblique rays up to
  // ~100 mm sideways. Where the ray crosses the face plane it is beyond the side: the true boxes
  // (tilted, off the sweep's centre line, turned) have every side backed.
  for (const SweptBox& s : three_swept_trays()) {
    EvidenceWorkspace ws;
    const BoxEvidence ev = measure_box(s.cloud, s.box, s.seed_pixel, s.rays, EvidenceConfig{}, ws);
    EXPECT_GT(ev.coverage, 0.9) << s.box.centre().transpose();
    for (int sd = 0; sd < 4; ++sd)
      EXPECT_GE(ev.side_support[static_cast<size_t>(sd)], 0.8)
          << s.box.centre().transpose() << " " << sd;
  }
}

TEST(BoxEvidence, FaceEdgesAlongTheRaysAreWhereTheFaceEnds) {
  // A tray's 300 x 200 top off the sweep's centre line, turned and tilted: its edges located on
  // the profiles across the sides, at the rays' crossings of the face plane, lie within a bin
  // or two outside the true sides (a carton's 300 x 180 end, 10 mm narrower on each side, is
  // told apart); at the points' own positions the pallet seen past a side is "inside" it.
  const Vec3 tray(300, 200, 120);
  for (const auto& [centre, rotation] : {std::pair{Vec3(-150, 100, 480), yaw_tilt(25, 0)},
                                         std::pair{Vec3(200, -210, 380), yaw_tilt(-60, 7)}}) {
    const SweptBox s = sweep_of(tray, centre, rotation);
    EvidenceWorkspace ws;
    const BoxEvidence ev = measure_box(s.cloud, s.box, s.seed_pixel, s.rays, EvidenceConfig{}, ws);
    const FaceFrame ff = face_frame(s.box, ev.grasp_face);
    const auto e = face_edges(side_profiles(s.cloud, ff, ev, 35.0, 35.0, 14, &s.rays), 3.0, 20.0);
    for (int sd = 0; sd < 4; ++sd) {
      const auto& edge = e[static_cast<size_t>(sd)];
      ASSERT_TRUE(edge.has_value()) << s.box.centre().transpose() << " " << sd;
      // The true side (offset 0) lies between the samples within RecognitionConfig's
      // size_margin_mm (4): a mixed pixel's footprint, a tilted face's wall seen just below it.
      EXPECT_LE(edge->inner, edge->outer) << s.box.centre().transpose() << " " << sd;
      EXPECT_LE(edge->inner, 4.0) << s.box.centre().transpose() << " " << sd;
      EXPECT_GE(edge->outer, -4.0) << s.box.centre().transpose() << " " << sd;
      EXPECT_LE(edge->outer, 10.0) << s.box.centre().transpose() << " " << sd;
    }
  }
}

TEST(BoxEvidence, ASideHiddenByAnOccluderIsSeenUpToItAndOpenUnderIt) {
  // Over x = 30..90 mm something stands 100 mm above the face (z = 150): the face (to x = 50)
  // is seen up to x = 30, the floor again from x = 90 on. Rays along -z.
  OrganizedCloud c = face_on_floor();
  for (Vec3& p : c.points_mm)
    if (p.x() > 30.0 && p.x() <= 90.0 && std::abs(p.y()) <= 40.0) p.z() = 150.0;
  const FaceFrame f = face(50, 30, Vec3(0, 0, 50));
  const SensorRays rays = SensorRays::parallel(-Vec3::UnitZ());
  const HiddenSideConfig config;
  const HiddenSide plus_x = hidden_side(c, f, region_of_face(), 1, rays, config);
  EXPECT_TRUE(plus_x.hidden);
  EXPECT_EQ(plus_x.hidden_bins, plus_x.bins);
  EXPECT_NEAR(plus_x.face_end_mm, -20.0, 2.0);  // the last face pixel, x = 29.5..30
  ASSERT_TRUE(plus_x.open_until_mm.has_value());
  EXPECT_NEAR(*plus_x.open_until_mm, 40.0, 2.0);  // the floor from x = 90 on
  // The opposite side ends at a drop: an edge, not hidden.
  const HiddenSide minus_x = hidden_side(c, f, region_of_face(), 0, rays, config);
  EXPECT_FALSE(minus_x.hidden);
  EXPECT_EQ(minus_x.edge_bins, minus_x.bins);
  // The face ending at the floor before the occluder (x = 20..30) is shorter than the box:
  // not hidden.
  for (Vec3& p : c.points_mm)
    if (p.x() > 20.0 && p.x() <= 30.0 && std::abs(p.y()) <= 30.0) p.z() = -130.0;
  const HiddenSide short_face = hidden_side(c, f, region_of_face(), 1, rays, config);
  EXPECT_FALSE(short_face.hidden);
  EXPECT_EQ(short_face.short_bins, short_face.bins);
  // The opposite side's edge, placed exactly: where the face ends (x = -50, pixels 2 mm apart).
  const auto at = side_offset(c, f, region_of_face(), 0, rays, config, 25.0, 5);
  ASSERT_TRUE(at.has_value());
  EXPECT_NEAR(*at, 0.0, 1.0);
  const FaceFrame moved = face(50, 30, Vec3(6, 0, 50));  // the box 6 mm off toward +x
  const auto back = side_offset(c, moved, region_of_face(), 0, rays, config, 25.0, 5);
  ASSERT_TRUE(back.has_value());
  EXPECT_NEAR(*back, 6.0, 1.0);
}

TEST(BoxEvidence, AnOccludersShadowEndingAtTheSideIsAnEdgeThere) {
  // Over the +x side, something 100 mm above the face (z = 150): beside y > 0 it covers
  // x = 30..90 (the side hidden), beside y < 0 only x = 44..50, the face's last 6 mm, with the
  // floor seen right after it (the edge of its shadow at the side). There the face ends between
  // its last pixel and that look past the plane: an edge bin, so the side is hidden and backed
  // (at main 0760ee3 neither: 1 of 2 bins, and a tray partly under an overhang was refused,
  // eval3d jumbled sweep seed 37). Rays along -z.
  OrganizedCloud c = face_on_floor();
  for (Vec3& p : c.points_mm) {
    if (std::abs(p.y()) > 40.0) continue;
    if ((p.y() > 0.0 && p.x() > 30.0 && p.x() <= 90.0) ||
        (p.y() <= 0.0 && p.x() > 44.0 && p.x() <= 50.0))
      p.z() = 150.0;
  }
  const FaceFrame f = face(50, 30, Vec3(0, 0, 50));
  const HiddenSide plus_x =
      hidden_side(c, f, region_of_face(), 1, SensorRays::parallel(-Vec3::UnitZ()), {});
  ASSERT_EQ(plus_x.bins, 2);
  EXPECT_EQ(plus_x.edge_bins, 1);
  EXPECT_EQ(plus_x.hidden_bins, 1);
  EXPECT_EQ(plus_x.short_bins, 0);
  EXPECT_TRUE(plus_x.hidden);
  // The floor seen only beyond the side's pose uncertainty (x = 60 on): hidden there too.
  for (Vec3& p : c.points_mm)
    if (p.y() <= 0.0 && p.y() >= -40.0 && p.x() > 50.0 && p.x() <= 60.0) p.z() = 150.0;
  const HiddenSide wider =
      hidden_side(c, f, region_of_face(), 1, SensorRays::parallel(-Vec3::UnitZ()), {});
  EXPECT_EQ(wider.edge_bins, 0);
  EXPECT_EQ(wider.hidden_bins, 2);
}

// Bins of the box's side walls (wall_extent) seen >= 135 mm down and past before 240 mm: below
// a 120 mm tray's height, above where any box flush under it would end. No bin may be seen
// deeper than max_seen_mm.
int deep_wall_bins(const OrganizedCloud& cloud, const OrientedBox& box, const BoxEvidence& ev,
                   const SensorRays& rays, double max_seen_mm, int* facing) {
  int deep = 0;
  *facing = 0;
  for (int sd = 0; sd < 4; ++sd) {
    const auto bins = wall_extent(cloud, box, ev, sd, rays, WallConfig{});
    *facing += !bins.empty();
    for (const WallBin& b : bins) {
      EXPECT_LE(b.seen_to_mm, max_seen_mm) << sd;
      if (b.ends_before_mm) {
        EXPECT_GT(*b.ends_before_mm, b.seen_to_mm);
      }
      deep += b.seen_to_mm >= 135.0 && b.ends_before_mm && *b.ends_before_mm < 240.0;
    }
  }
  return deep;
}

TEST(BoxEvidence, AWallFacingTheSensorIsSeenDownToItsBottomAndEndsThere) {
  // eval3d jumbled sweep seed 4: a carton tilted 8 deg on hidden boxes; its high side's wall
  // faces up, seen to ~140-165 mm and past from ~180-230 mm on 4 bins (elsewhere down to the
  // surface it rests on, ~220 mm, which meets the wall's plane). A tray tilted so with nothing
  // under it: its wall is never seen deeper than its height (+ 15 mm). Walls turned away from
  // the sensor give nothing.
  const sim::Scenario3d s =
      sim::simulate_scenario(sim::SceneKind::jumbled, sim::SensorKind::sweep, 4);
  const sim::BoxTruth* carton = nullptr;
  for (const sim::BoxTruth& t : s.truth)
    if ((t.box.centre() - Vec3(-172, 39, 407)).norm() < 5.0) carton = &t;
  ASSERT_NE(carton, nullptr);
  const sim::SweepConfig sc;
  const SensorRays rays = SensorRays::swept(sc.start_world, sc.direction_world);
  const OrganizedCloud cloud = filter_range_image(s.cloud, RangeFilterConfig{}).cloud;
  double best = 1e300;
  Vec2 seed_pixel;
  for (int r = 0; r < cloud.height; ++r)
    for (int col = 0; col < cloud.width; ++col) {
      const Vec3& p = cloud.at(r, col);
      if (OrganizedCloud::valid(p) && (p - carton->grasp_position_world).squaredNorm() < best)
        best = (p - carton->grasp_position_world).squaredNorm(), seed_pixel = Vec2(col, r);
    }
  EvidenceWorkspace ws;
  const BoxEvidence ev = measure_box(cloud, carton->box, seed_pixel, rays, EvidenceConfig{}, ws);
  int facing = 0;
  EXPECT_GE(deep_wall_bins(cloud, carton->box, ev, rays, 300.0, &facing), 3);
  EXPECT_GE(facing, 1);
  EXPECT_LE(facing, 3);
  const SweptBox tray = sweep_of(Vec3(300, 200, 120), Vec3(60, -30, 420), yaw_tilt(20, 8));
  const BoxEvidence tray_ev =
      measure_box(tray.cloud, tray.box, tray.seed_pixel, tray.rays, EvidenceConfig{}, ws);
  EXPECT_EQ(deep_wall_bins(tray.cloud, tray.box, tray_ev, tray.rays, 135.0, &facing), 0);
  EXPECT_GE(facing, 1);
  EXPECT_LE(facing, 3);
}

TEST(BoxEvidence, ASeamShowsWhereTheScanLinesDipAndNotWhereTheyRunOn) {
  // The face of face_on_floor (rows along x, 2 mm apart) and the line x = 0 across it: every row
  // within the face (|y| <= 30, 15 mm end margins) crosses it cleanly.
  OrganizedCloud c = face_on_floor();
  const FaceFrame ff = face(50, 30, Vec3(0, 0, 50));
  const SeamConfig cfg;
  const SensorRays rays = SensorRays::parallel(-Vec3::UnitZ());
  const SeamEvidence clean = seam_evidence(c, ff, region_of_face(), 0, 0.0, rays, 120.0, cfg);
  EXPECT_EQ(clean.crossings, 15);  // y = -13.5 .. 14.5 in 2 mm steps
  EXPECT_EQ(clean.clean, 15);
  EXPECT_EQ(clean.gaps, 0);
  // A joint: the pixel just left of x = 0 dips 40 mm in every row, or is missing.
  for (int r = 0; r < c.height; ++r) {
    Vec3& p = c.at(r, 74);  // x = -1.5
    if (r % 2)
      p.z() -= 40.0;
    else
      p = Vec3::Constant(NAN);
  }
  const SeamEvidence joint = seam_evidence(c, ff, region_of_face(), 0, 0.0, rays, 120.0, cfg);
  EXPECT_EQ(joint.crossings, 15);
  EXPECT_EQ(joint.gaps, 15);
  EXPECT_EQ(joint.clean, 0);
  // A line along the rows (v = 0) is crossed by none of them.
  EXPECT_EQ(seam_evidence(c, ff, region_of_face(), 1, 0.0, rays, 120.0, cfg).crossings, 0);
}

TEST(BoxEvidence, AJointDipsOnlyAsDeepAsTheRaysGetIntoIt) {
  const double inf = std::numeric_limits<double>::infinity();
  // Rays along the walls reach the floor: a 1 mm joint in 4 mm footprints, at worst halved
  // between two of them: 0.5 / 4 of 120 mm.
  EXPECT_NEAR(joint_dip_mm(1.0, 4.0, inf, 120.0), 15.0, 0.1);
  EXPECT_NEAR(joint_dip_mm(8.0, 4.0, inf, 120.0), 120.0, 1e-9);  // a footprint wholly inside
  // Footprints 0.25 mm across the joint, rays getting 100 mm deep per mm across it: the worst
  // phase balances the footprint ending at x and the one straddling the far wall,
  // x - F / 2 = (g^2 - x^2) / (2 F): x = 0.8107, 100 (x - F / 2) = 68.6 mm.
  EXPECT_NEAR(joint_dip_mm(1.0, 0.25, 100.0, 120.0), 68.6, 1.0);
  // A ray 5 deg off the walls gets 11.4 mm into a 1 mm joint: never a 35 mm dip.
  EXPECT_LT(joint_dip_mm(1.0, 0.25, 1.0 / std::tan(deg2rad(5.0)), 120.0), 11.5);
  EXPECT_EQ(joint_dip_mm(0.0, 4.0, inf, 120.0), 0.0);
}

TEST(BoxEvidence, ACleanCrossingDecidesOnlyWhereAJointWouldHaveShown) {
  // The seam of the test above (pixels 2 mm apart across it, every row crossing it cleanly).
  OrganizedCloud c = face_on_floor();
  const FaceFrame ff = face(50, 30, Vec3(0, 0, 50));
  SeamConfig cfg;
  cfg.min_joint_mm = 2.0;
  // Vertical rays along the joint's walls: a 2 mm joint halves at worst into two footprints,
  // 60 mm deep over 120 mm of floor (decisive: >= 20 + 15 mm), 30 mm over 60 mm (not).
  const SensorRays down = SensorRays::parallel(-Vec3::UnitZ());
  EXPECT_EQ(seam_evidence(c, ff, region_of_face(), 0, 0.0, down, 120.0, cfg).decisive, 15);
  EXPECT_EQ(seam_evidence(c, ff, region_of_face(), 0, 0.0, down, 60.0, cfg).decisive, 0);
  // Rays 10 deg off the vertical across the joint get 11 mm into it: no crossing decides.
  const SensorRays oblique =
      SensorRays::parallel(Vec3(std::sin(deg2rad(10.0)), 0.0, -std::cos(deg2rad(10.0))));
  const SeamEvidence se = seam_evidence(c, ff, region_of_face(), 0, 0.0, oblique, 120.0, cfg);
  EXPECT_EQ(se.clean, 15);
  EXPECT_EQ(se.decisive, 0);
  // Something 100 mm in front of the face over the line in 5 rows hides it there: neither
  // clean nor a gap.
  for (int r = 0; r < c.height; ++r)
    for (int col = 0; col < c.width; ++col) {
      Vec3& p = c.at(r, col);
      if (OrganizedCloud::valid(p) && std::abs(p.x()) < 10.0 && p.y() > 4.0 && p.y() < 14.0)
        p.z() += 100.0;
    }
  const SeamEvidence hidden = seam_evidence(c, ff, region_of_face(), 0, 0.0, down, 120.0, cfg);
  EXPECT_EQ(hidden.hidden, 5);
  EXPECT_EQ(hidden.crossings, 10);
  EXPECT_EQ(hidden.gaps, 0);
}

// The pixel (col, row) whose point lies nearest to q.
Vec2 nearest_pixel(const OrganizedCloud& cloud, const Vec3& q) {
  double best = std::numeric_limits<double>::infinity();
  Vec2 px = Vec2::Zero();
  for (int r = 0; r < cloud.height; ++r)
    for (int c = 0; c < cloud.width; ++c) {
      const Vec3& p = cloud.at(r, c);
      if (!OrganizedCloud::valid(p) || (p - q).squaredNorm() >= best) continue;
      best = (p - q).squaredNorm();
      px = Vec2(c, r);
    }
  return px;
}

}  // namespace
}  // namespace depal::algo

namespace depal::algo {
namespace {

// The fast classification paths (EvidenceConfig::exact_classification false) against the slab
// tests one pixel at a time, in one reused workspace each: every true box and poses around it
// (shifted up to 40 mm, turned up to 10 deg about each axis), with `larger` also the
// 600 x 400 x 250 box of another model at its -x -y +z corner, measured in full and with limits:
// the same evidence bit for bit. The fast workspace's ids run over at pose `overflow_at`.
struct FastAndExact {
  int poses = 0;
  long pixels = 0;       // region pixels
  long by_slabs = 0;     // pixels classified by the slab tests, fast paths
  long exact_slabs = 0;  // ... one pixel at a time
};
void expect_fast_as_exact(const sim::Scenario3d& s, const SensorRays& rays, unsigned seed,
                          bool larger, int overflow_at, FastAndExact& out) {
  const std::vector<double> lengths = ray_lengths(s.cloud, rays);
  EvidenceConfig fast, exact;
  exact.exact_classification = true;
  EvidenceLimits limits;
  limits.max_contradiction_fraction = 0.02;
  limits.min_coverage = 0.6;
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> shift(-40.0, 40.0), turn(-10.0, 10.0);
  EvidenceWorkspace ws_fast, ws_exact;
  for (const sim::BoxTruth& t : s.truth)
    for (int k = 0; k < (larger ? 5 : 4); ++k) {
      OrientedBox box = t.box;
      if (k == 4) {
        box.size_mm = Vec3(600, 400, 250);
        box.T_world_box.translation() +=
            box.T_world_box.linear() *
            (0.5 * (Vec3(600, 400, -250) - t.box.size_mm.cwiseProduct(Vec3(1, 1, -1))));
      } else if (k > 0) {
        box.T_world_box.translation() += Vec3(shift(rng), shift(rng), shift(rng) / 4.0);
        box.T_world_box.linear() = (Eigen::AngleAxisd(deg2rad(turn(rng)), Vec3::UnitZ()) *
                                    Eigen::AngleAxisd(deg2rad(turn(rng)), Vec3::UnitX()) *
                                    Eigen::AngleAxisd(deg2rad(turn(rng)), Vec3::UnitY()))
                                       .toRotationMatrix() *
                                   box.T_world_box.linear();
      }
      if (out.poses == overflow_at) ws_fast.id = std::numeric_limits<uint32_t>::max() >> 3;
      const Vec2 seed_px = nearest_pixel(s.cloud, face_frame(box, grasp_face_of(box)).centre);
      for (const EvidenceLimits* l :
           std::initializer_list<const EvidenceLimits*>{nullptr, &limits}) {
        const BoxEvidence a = measure_box(s.cloud, box, seed_px, rays, fast, ws_fast, lengths, l);
        const BoxEvidence b = measure_box(s.cloud, box, seed_px, rays, exact, ws_exact, lengths, l);
        expect_same_evidence(a, b);
        EXPECT_EQ(a.complete, b.complete);
        EXPECT_GE(b.slab_pixels, b.region_pixels);
        out.pixels += a.region_pixels;
        out.by_slabs += a.slab_pixels;
        out.exact_slabs += b.slab_pixels;
      }
      ++out.poses;
    }
}

TEST(BoxEvidence, CameraRaysAreClassifiedWithoutDivisionsAsByTheSlabTests) {
  // Central rays: the division-free classification against the slab tests alone, on simulated
  // camera clouds of a jumbled pile and a neat layer (expect_fast_as_exact), and all but a few
  // pixels decided without the slab tests.
  FastAndExact n;
  for (const auto kind : {sim::SceneKind::jumbled, sim::SceneKind::neat}) {
    const sim::Scenario3d s = sim::simulate_scenario(kind, sim::SensorKind::camera, 4);
    expect_fast_as_exact(s, SensorRays::central(s.T_world_sensor.at(0).translation()), 7, false, -1,
                         n);
  }
  EXPECT_GT(n.poses, 40);
  EXPECT_GT(n.pixels, 1000000);
  EXPECT_LT(n.by_slabs, n.pixels / 1000);
}

TEST(BoxEvidence, FourPixelsAtOnceAreClassifiedAsOneByOne) {
  // Swept and parallel rays: the slab tests of four pixels at once against one pixel at a time,
  // on simulated sweeps of a jumbled pile and a neat layer (expect_fast_as_exact, with the
  // larger box of another model at each true box's corner; the ids run over once).
  FastAndExact n;
  for (const auto kind : {sim::SceneKind::jumbled, sim::SceneKind::neat}) {
    const sim::Scenario3d s = sim::simulate_scenario(kind, sim::SensorKind::sweep, 4);
    const Vec3 first = s.T_world_sensor.front().translation();
    for (const SensorRays& rays :
         {SensorRays::swept(first, s.T_world_sensor.back().translation() - first),
          SensorRays::parallel(-Vec3::UnitZ())})
      expect_fast_as_exact(s, rays, 11, true, 40, n);
  }
  EXPECT_GT(n.poses, 100);
  EXPECT_GT(n.pixels, 1000000);
  EXPECT_EQ(n.by_slabs, n.exact_slabs);
}

TEST(BoxEvidence, EigenSumsAsTheFourPixelTestsAssume) {
  // classify4_avx repeats the scalar code's arithmetic lane by lane, so it must sum as Eigen
  // does: Mat3 * Vec3 rows 0 and 1 as (a0 + a1) + a2, row 2 as a0 + (a1 + a2); Vec3.dot as
  // (a0 + a1) + a2. Either order differs from the other in ~10 % of random cases.
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-2000.0, 2000.0);
  int product_off = 0, dot_off = 0, other_order = 0;
  for (int n = 0; n < 100000; ++n) {
    Mat3 R;
    for (int i = 0; i < 9; ++i) R.data()[i] = u(rng) / 2000.0;
    const Vec3 v(u(rng), u(rng), u(rng)), w(u(rng), u(rng), u(rng));
    const Vec3 Rv = R * v;
    for (int i = 0; i < 3; ++i) {
      const double a0 = R(i, 0) * v[0], a1 = R(i, 1) * v[1], a2 = R(i, 2) * v[2];
      product_off += Rv[i] != (i < 2 ? (a0 + a1) + a2 : a0 + (a1 + a2));
      other_order += Rv[i] != (i < 2 ? a0 + (a1 + a2) : (a0 + a1) + a2);
    }
    dot_off += v.dot(w) != (v[0] * w[0] + v[1] * w[1]) + v[2] * w[2];
  }
  EXPECT_EQ(product_off, 0);
  EXPECT_EQ(dot_off, 0);
  EXPECT_GT(other_order, 10000);
}

TEST(BoxEvidence, ASweepsSideCrossingsAreCountedWhereverTheirPointsLie) {
  // The crossings near a side are searched only among the pixels whose point lies within the
  // side's strip along the sweep's motion (a swept ray stays in its scan plane): every crossing
  // of the strip is still counted. Against every pixel of the window, crossed with the face
  // plane here: the same face, occluder and look-past counts on every side of boxes turned,
  // tilted and shifted off their true pose (the hypotheses' case), and of a wall.
  const HiddenSideConfig config;
  int counted = 0;
  for (const SweptBox& s : three_swept_trays()) {
    EvidenceWorkspace ws;
    const BoxEvidence ev = measure_box(s.cloud, s.box, s.seed_pixel, s.rays, EvidenceConfig{}, ws);
    for (const Vec3& off : {Vec3(0, 0, 0), Vec3(60, -35, 10), Vec3(-45, 50, -5)}) {
      OrientedBox box = s.box;
      box.T_world_box.translation() += off;
      const FaceFrame ff = face_frame(box, ev.grasp_face);
      for (int sd = 0; sd < 4; ++sd) {
        const HiddenSide hs = hidden_side(s.cloud, ff, ev, sd, s.rays, config);
        // Every pixel of the window, its ray crossed with the face plane.
        int face = 0, occluder = 0, behind = 0;
        const bool across_u = sd < 2;
        const double sign = (sd & 1) ? 1.0 : -1.0;
        const double half = across_u ? ff.half.x() : ff.half.y();
        const double along_len =
            2.0 * ((across_u ? ff.half.y() : ff.half.x()) - config.corner_margin_mm);
        for (int r = std::max(0, ev.row_min - config.window_px);
             r <= std::min(s.cloud.height - 1, ev.row_max + config.window_px); ++r)
          for (int col = std::max(0, ev.col_min - config.window_px);
               col <= std::min(s.cloud.width - 1, ev.col_max + config.window_px); ++col) {
            const Vec3& p = s.cloud.at(r, col);
            if (!OrganizedCloud::valid(p)) continue;
            const Vec3 o = s.rays.origin_for(p);
            const Vec3 d = p - o;
            const Vec3 at = o + d * ((ff.centre - o).dot(ff.normal) / d.dot(ff.normal));
            const double off_side = sign * (at - ff.centre).dot(across_u ? ff.u : ff.v) - half;
            const double a = (at - ff.centre).dot(across_u ? ff.v : ff.u) + 0.5 * along_len;
            if (off_side < -config.inside_mm || off_side > config.reach_mm || a < 0.0 ||
                a >= along_len)
              continue;
            const double depth = -(p - ff.centre).dot(ff.normal);
            face += std::abs(depth) <= config.face_tolerance_mm;
            occluder += depth <= -config.occluder_mm;
            behind += depth >= config.behind_mm;
          }
        EXPECT_EQ(hs.face_samples, face) << s.box.centre().transpose() << " " << sd;
        EXPECT_EQ(hs.occluder_samples, occluder) << s.box.centre().transpose() << " " << sd;
        EXPECT_EQ(hs.behind_samples, behind) << s.box.centre().transpose() << " " << sd;
        counted += face + occluder + behind;
      }
    }
  }
  EXPECT_GT(counted, 10000);
}

}  // namespace
}  // namespace depal::algo
